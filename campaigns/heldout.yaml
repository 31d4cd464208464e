description: >
  As it ran, before the acceptance study (every child placed; phototaxis' 1/d^2 lamp at 0.04: pinned below).
  Both paper experiments at the adopted defaults (configs/phototaxis.yaml, configs/rf_localization.yaml) on 40
  held-out repeats each, seeds that chose nothing: 2000-2009 as the paper command runs them, then 3000-5009 as one
  sweep per behaviour; then every table of the paper on all 40 with 95 % intervals and the hand-wired ceiling
  beside them (mjx-khepera heldout --ceiling).
  Commit: phototaxis/, rf_localization/ into results/, the two sweeps into results/heldout/, heldout.md into results/.
steps:
  - name: phototaxis
    run: configs/phototaxis.yaml
    set: [seed=2000, optimiser.params.acceptance=every_child, "env.sensors.light_attenuation=[0.0, 0.0, 1.0]", env.sensors.light_intensity=0.04]
  - name: rf_localization
    run: configs/rf_localization.yaml
    set: [optimiser.params.acceptance=every_child]
  - name: phototaxis_heldout
    run: configs/phototaxis.yaml
    set: [seed=2000, optimiser.params.acceptance=every_child, "env.sensors.light_attenuation=[0.0, 0.0, 1.0]", env.sensors.light_intensity=0.04, name=phototaxis_heldout, "sweep=[{seed: 3000}, {seed: 4000}, {seed: 5000}]"]
  - name: rf_localization_heldout
    run: configs/rf_localization.yaml
    set: [seed=2000, optimiser.params.acceptance=every_child, name=rf_localization_heldout, "sweep=[{seed: 3000}, {seed: 4000}, {seed: 5000}]"]
  - name: heldout
    heldout: [phototaxis, rf_localization, phototaxis_heldout, rf_localization_heldout]
    args: [--ceiling]  # the hand-wired vehicles beside the evolved figures
