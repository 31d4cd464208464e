description: >
  The control step's short reductions written out as elementwise operations (mjx_khepera/_src/sim/short_axis.py)
  against numpy-style reductions, decided as a change of results (results/ablation/notes.md, addendum of
  2026-12-24 14:00 UTC, declared before its runs): both paper experiments at today's defaults, 50 repeats each on
  the selection seeds 800-849, the same initial populations for both forms (paired), on one machine in one call;
  phototaxis on Table 4 alone (robustness tests off), RF on every table. The `*_reduced` steps are run by the tree
  of commit 1175e58 (the reductions), the `*_written_out` steps by this one, each with `--only`; then the table of
  all four (`mjx-khepera ablation`). Write the decision as results/ablation/step_reductions.md, with the runs'
  reports (their folders too where the tree has room).
steps:
  - name: phototaxis_reduced
    run: configs/phototaxis.yaml
    set: [name=phototaxis_reduced, seed=800, optimiser.repeats=50, "evaluation.robustness=[]"]
  - name: rf_localization_reduced
    run: configs/rf_localization.yaml
    set: [name=rf_localization_reduced, seed=800, optimiser.repeats=50]
  - name: phototaxis_written_out
    run: configs/phototaxis.yaml
    set: [name=phototaxis_written_out, seed=800, optimiser.repeats=50, "evaluation.robustness=[]"]
  - name: rf_localization_written_out
    run: configs/rf_localization.yaml
    set: [name=rf_localization_written_out, seed=800, optimiser.repeats=50]
  - name: step_reductions
    ablation: [phototaxis_reduced, rf_localization_reduced, phototaxis_written_out, rf_localization_written_out]
