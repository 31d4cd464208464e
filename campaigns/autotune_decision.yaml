description: >
  XLA:GPU's kernels chosen by rule (--xla_gpu_autotune_level=0) instead of by timing, decided as a change of
  results (results/ablation/notes.md, addendum of 2026-12-24 16:15 UTC, declared before its runs). Run it under
  XLA_FLAGS=--xla_gpu_autotune_level=0, which each summary records: both paper experiments at today's defaults, 50
  repeats each on the selection seeds 800-849, phototaxis on Table 4 alone (robustness tests off), RF on every
  table. They pair with the committed results/ablation/phototaxis_rounds4 and rf_localization_rounds4 (autotuned):
  `mjx-khepera ablation` over the four folders gives the decision. Commit the folders into results/ablation/ and
  the table as results/ablation/autotune.md.
steps:
  - name: phototaxis_autotune0
    run: configs/phototaxis.yaml
    set: [name=phototaxis_autotune0, seed=800, optimiser.repeats=50, "evaluation.robustness=[]"]
  - name: rf_localization_autotune0
    run: configs/rf_localization.yaml
    set: [name=rf_localization_autotune0, seed=800, optimiser.repeats=50]
