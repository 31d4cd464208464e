description: >
  As it ran, before the acceptance study (every child placed; phototaxis' 1/d^2 lamp at 0.04: pinned below).
  Phototaxis on its 40 held-out repeats with the lamp at the TR spot, run only if campaigns/ablation_lamp_tr.yaml's
  rule adopts it (results/ablation/notes.md): seeds 2000-2009 as the paper command runs them, then 3000-5009 as one
  sweep; then the held-out tables of both behaviours (RF reads nothing of the lamp: its committed held-out runs
  stand) with the hand-wired ceiling. Commit phototaxis/ into results/, the sweep into results/heldout/, heldout.md
  into results/.
steps:
  - name: phototaxis
    run: configs/phototaxis.yaml
    set: [seed=2000, optimiser.params.acceptance=every_child, "env.sensors.light_attenuation=[0.0, 0.0, 1.0]", env.sensors.light_intensity=0.04, "env.arena.source=[TR]", "evaluation.start_positions=[TL, BL, BR, CO]"]
  - name: phototaxis_heldout
    run: configs/phototaxis.yaml
    set: [seed=2000, optimiser.params.acceptance=every_child, "env.sensors.light_attenuation=[0.0, 0.0, 1.0]", env.sensors.light_intensity=0.04, name=phototaxis_heldout, "env.arena.source=[TR]", "evaluation.start_positions=[TL, BL, BR, CO]",
          "sweep=[{seed: 3000}, {seed: 4000}, {seed: 5000}]"]
  - name: heldout
    heldout: [phototaxis, results/rf_localization, phototaxis_heldout, results/heldout/rf_localization]
    args: [--ceiling]
