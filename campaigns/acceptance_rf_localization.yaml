description: >
  PDE's acceptance crossed with the wheels, RF-localization (results/ablation/notes.md, addendum of 2026-12-23,
  declared before its runs): 50 repeats on the selection seeds 700-749 per variant, paired, every table (Tables
  5-8). Every child placed (with the forward drive, and the probe's rule), then Abbass's rule with the same
  crossing, its open choices and the 15-parent floor (reported only). Then the table over both behaviours (the
  phototaxis folders from campaigns/acceptance_phototaxis.yaml, once committed). Commit both folders into
  results/ablation/.
steps:
  - name: rf_localization_placed
    run: configs/rf_localization.yaml
    set: [name=rf_localization_placed, seed=700, optimiser.repeats=50,
          "sweep=[{seed: 700}, {env.controller.wheel_drive: forward}, {optimiser.params.acceptance: dominates_next}]"]
  - name: rf_localization_dominates
    run: configs/rf_localization.yaml
    set: [name=rf_localization_dominates, seed=700, optimiser.repeats=50,
          "sweep=[{optimiser.params.acceptance: dominates},
                  {optimiser.params.acceptance: dominates, env.controller.wheel_drive: forward},
                  {optimiser.params.acceptance: dominates, optimiser.params.trial_episodes: fresh},
                  {optimiser.params.acceptance: dominates, optimiser.params.on_bound: last_child},
                  {optimiser.params.acceptance: dominates, optimiser.params.min_parents: 15}]"]
