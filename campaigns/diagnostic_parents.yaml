description: >
  As it ran, before the acceptance study (every child placed; phototaxis' 1/d^2 lamp at 0.04: pinned below).
  A diagnostic, never adopted (results/ablation/notes.md, declared 2026-12-22 15:31 UTC before its run): phototaxis
  with PDE-EMO breeding from at least 15 parents (optimiser.params.min_parents=15; the paper's step 3.2 stops at
  three), 20 repeats on the selection seeds 0-19, paired with results/ablation/phototaxis_control_32ms; then the
  table. Commit the step folder into results/ablation/ and the table as results/ablation/diagnostic_parents_32ms.md.
steps:
  - name: phototaxis_parents15_32ms
    run: configs/phototaxis.yaml
    set: [optimiser.params.acceptance=every_child, "env.sensors.light_attenuation=[0.0, 0.0, 1.0]", env.sensors.light_intensity=0.04, name=phototaxis_parents15_32ms, seed=0, optimiser.repeats=20, "optimiser.params={crossover_rate: 0.7, mutation_rate: 0.01, min_parents: 15}"]
  - name: ablation
    ablation: [results/ablation/phototaxis_control_32ms, phototaxis_parents15_32ms]
    notes: results/ablation/notes.md
