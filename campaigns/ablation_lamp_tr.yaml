description: >
  As it ran, before the acceptance study (every child placed; phototaxis' 1/d^2 lamp at 0.04: pinned below).
  Where the lamp stands (results/ablation/notes.md, addendum of 2026-12-22 14:25 UTC, declared before its run):
  phototaxis with the lamp at the TR spot (0.4, 0.4) instead of the corner itself, the TR start pose left out of its
  start-pose test, 20 repeats on the selection seeds 0-19 paired with results/ablation/phototaxis_control_32ms;
  then the table by the declared rule. Commit the step folder into results/ablation/ and the table as
  results/ablation/lamp_tr_32ms.md.
steps:
  - name: phototaxis_lamp_tr_32ms
    run: configs/phototaxis.yaml
    set: [optimiser.params.acceptance=every_child, "env.sensors.light_attenuation=[0.0, 0.0, 1.0]", env.sensors.light_intensity=0.04, name=phototaxis_lamp_tr_32ms, seed=0, optimiser.repeats=20, "env.arena.source=[TR]",
          "evaluation.start_positions=[TL, BL, BR, CO]"]
  - name: ablation
    ablation: [results/ablation/phototaxis_control_32ms, phototaxis_lamp_tr_32ms]
    notes: results/ablation/notes.md
