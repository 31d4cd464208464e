description: >
  As it ran, before the acceptance study (every child placed; phototaxis' 1/d^2 lamp at 0.04: pinned below).
  V from the body's motion and the 1/d lamp at 0.03, at the 32 ms model (results/ablation/notes.md, addendum of
  2026-12-22 14:10 UTC, declared before its runs): 20 repeats on the selection seeds 0-19 per row, paired with
  results/ablation/*_control_32ms (today's defaults, the same seeds and initial populations); then the table by the
  declared rule. Commit the step folders into results/ablation/ and the table as results/ablation/motion_32ms.md.
steps:
  - name: phototaxis_motion_32ms
    run: configs/phototaxis.yaml
    set: [optimiser.params.acceptance=every_child, "env.sensors.light_attenuation=[0.0, 0.0, 1.0]", env.sensors.light_intensity=0.04, name=phototaxis_motion_32ms, seed=0, optimiser.repeats=20, env.task.speed_reading=motion]
  - name: rf_localization_motion_32ms
    run: configs/rf_localization.yaml
    set: [optimiser.params.acceptance=every_child, name=rf_localization_motion_32ms, seed=0, optimiser.repeats=20, env.task.speed_reading=motion]
  - name: phototaxis_lamp03_32ms
    run: configs/phototaxis.yaml
    set: [optimiser.params.acceptance=every_child, "env.sensors.light_attenuation=[0.0, 0.0, 1.0]", env.sensors.light_intensity=0.04, name=phototaxis_lamp03_32ms, seed=0, optimiser.repeats=20, "env.sensors.light_attenuation=[0.0, 1.0, 0.0]",
          env.sensors.light_intensity=0.03]
  - name: phototaxis_motion_lamp03_32ms
    run: configs/phototaxis.yaml
    set: [optimiser.params.acceptance=every_child, "env.sensors.light_attenuation=[0.0, 0.0, 1.0]", env.sensors.light_intensity=0.04, name=phototaxis_motion_lamp03_32ms, seed=0, optimiser.repeats=20, env.task.speed_reading=motion,
          "env.sensors.light_attenuation=[0.0, 1.0, 0.0]", env.sensors.light_intensity=0.03]
  - name: ablation
    ablation: [results/ablation/phototaxis_control_32ms, results/ablation/rf_localization_control_32ms,
               phototaxis_motion_32ms, rf_localization_motion_32ms, phototaxis_lamp03_32ms,
               phototaxis_motion_lamp03_32ms]
    notes: results/ablation/notes.md
