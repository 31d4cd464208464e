description: >
  The ablation's addendum (results/ablation_notes.md, declared before the readings were tested): when the forward
  wheel drive and a lamp both pass the rule, phototaxis with both together, on the same 20 paired selection repeats
  (seeds 0-19), then the ablation table over the readings and this row. The lamp here is the one the readings
  adopted; the table pairs this row with the readings run's base (the same seeds and initial populations).
  Commit the step folder into results/ablation/ and rebuild results/ablation.md.
steps:
  - name: phototaxis_combined
    run: configs/phototaxis.yaml
    set: [name=phototaxis_combined, seed=0, optimiser.repeats=20, env.controller.wheel_drive=forward,
          "env.sensors.light_attenuation=[0.0, 1.0, 0.0]", env.sensors.light_intensity=0.03]
