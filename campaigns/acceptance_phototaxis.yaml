description: >
  PDE's acceptance crossed with the readings that interact with it, phototaxis (results/ablation/notes.md, addendum
  of 2026-12-23, declared before its runs): 50 repeats on the selection seeds 700-749 per variant, every variant
  from the same initial populations (paired), Table 4 only (robustness tests off: phototaxis is decided on its
  tests). Two sweeps, so that the variants without refill rounds do not pay for them: every child placed (the
  lamp and the wheels crossed, and the probe's rule, dominates_next), then Abbass's rule (dominates) crossed the
  same way, with its open choices (fresh trial episodes; the last child placed at the bound) and the 15-parent
  floor (a departure, reported only). Commit both folders into results/ablation/ and rebuild results/ablation.md.
steps:
  - name: phototaxis_placed
    run: configs/phototaxis.yaml
    set: [name=phototaxis_placed, seed=700, optimiser.repeats=50, "evaluation.robustness=[]",
          "sweep=[{seed: 700},
                  {env.sensors.light_attenuation: [0.0, 1.0, 0.0], env.sensors.light_intensity: 0.05},
                  {env.controller.wheel_drive: forward},
                  {env.sensors.light_attenuation: [0.0, 1.0, 0.0], env.sensors.light_intensity: 0.05,
                   env.controller.wheel_drive: forward},
                  {optimiser.params.acceptance: dominates_next}]"]
  - name: phototaxis_dominates
    run: configs/phototaxis.yaml
    set: [name=phototaxis_dominates, seed=700, optimiser.repeats=50, "evaluation.robustness=[]",
          "sweep=[{optimiser.params.acceptance: dominates},
                  {optimiser.params.acceptance: dominates,
                   env.sensors.light_attenuation: [0.0, 1.0, 0.0], env.sensors.light_intensity: 0.05},
                  {optimiser.params.acceptance: dominates, env.controller.wheel_drive: forward},
                  {optimiser.params.acceptance: dominates,
                   env.sensors.light_attenuation: [0.0, 1.0, 0.0], env.sensors.light_intensity: 0.05,
                   env.controller.wheel_drive: forward},
                  {optimiser.params.acceptance: dominates, optimiser.params.trial_episodes: fresh},
                  {optimiser.params.acceptance: dominates, optimiser.params.on_bound: last_child},
                  {optimiser.params.acceptance: dominates, optimiser.params.min_parents: 15}]"]
