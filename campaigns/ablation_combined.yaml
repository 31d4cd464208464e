description: >
  As it ran, before the acceptance study (every child placed; phototaxis' 1/d^2 lamp at 0.04: pinned below).
  The ablation's addendum (results/ablation/notes.md, declared before the readings had test results): phototaxis with
  the forward wheel drive and a lamp together, on the same 20 paired selection repeats (seeds 0-19), for the case
  where both pass the rule. Run with the 1/d lamp at 0.03 (the landscape check's best) while the readings were
  tested, before their outcome was known; since neither passed, the rule reports it only. The ablation table pairs
  it with the readings run's base (the same seeds and initial populations): commit the step folder into
  results/ablation/ and rebuild results/ablation/study_64ms.md with mjx-khepera ablation.
steps:
  - name: phototaxis_combined
    run: configs/phototaxis.yaml
    set: [optimiser.params.acceptance=every_child, "env.sensors.light_attenuation=[0.0, 0.0, 1.0]", env.sensors.light_intensity=0.04, name=phototaxis_combined, seed=0, optimiser.repeats=20, env.controller.wheel_drive=forward,
          "env.sensors.light_attenuation=[0.0, 1.0, 0.0]", env.sensors.light_intensity=0.03]
