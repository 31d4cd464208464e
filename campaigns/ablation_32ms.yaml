description: >
  As it ran, before the acceptance study (every child placed; phototaxis' 1/d^2 lamp at 0.04: pinned below).
  The forward wheel drive measured again at the 32 ms model (results/ablation/notes.md, addendum of 2026-12-22,
  declared before its runs): phototaxis and RF with env.controller.wheel_drive forward, 20 repeats on the selection
  seeds 0-19, paired with results/ablation/*_control_32ms (today's defaults, the same seeds and initial
  populations); then the table by the declared rule. Commit the two step folders into results/ablation/ and the
  table as results/ablation/forward_32ms.md.
steps:
  - name: phototaxis_forward_32ms
    run: configs/phototaxis.yaml
    set: [optimiser.params.acceptance=every_child, "env.sensors.light_attenuation=[0.0, 0.0, 1.0]", env.sensors.light_intensity=0.04, name=phototaxis_forward_32ms, seed=0, optimiser.repeats=20, env.controller.wheel_drive=forward]
  - name: rf_localization_forward_32ms
    run: configs/rf_localization.yaml
    set: [optimiser.params.acceptance=every_child, name=rf_localization_forward_32ms, seed=0, optimiser.repeats=20, env.controller.wheel_drive=forward]
  - name: ablation
    ablation: [results/ablation/phototaxis_control_32ms, results/ablation/rf_localization_control_32ms,
               phototaxis_forward_32ms, rf_localization_forward_32ms]
    notes: results/ablation/notes.md
