description: >
  Both paper experiments at the defaults the acceptance study adopted (PDE's acceptance "dominates"; phototaxis'
  1/d lamp at 0.05: results/ablation.md) on 40 held-out repeats each, from seeds never used before: 6000-6009 as the
  paper command runs them (the configs' seed), then 6010-6039 as one sweep per behaviour; then every table of the
  paper on all 40 with 95 % intervals and the hand-wired ceiling beside them (mjx-khepera heldout --ceiling).
  Commit phototaxis/ and rf_localization/ into results/, the two sweeps into results/heldout/, heldout.md into
  results/; then rebuild the paper report from results/phototaxis and results/rf_localization.
steps:
  - name: phototaxis
    run: configs/phototaxis.yaml
  - name: rf_localization
    run: configs/rf_localization.yaml
  - name: phototaxis_heldout
    run: configs/phototaxis.yaml
    set: [name=phototaxis_heldout, "sweep=[{seed: 6010}, {seed: 6020}, {seed: 6030}]"]
  - name: rf_localization_heldout
    run: configs/rf_localization.yaml
    set: [name=rf_localization_heldout, "sweep=[{seed: 6010}, {seed: 6020}, {seed: 6030}]"]
  - name: heldout
    heldout: [phototaxis, rf_localization, phototaxis_heldout, rf_localization_heldout]
    args: [--ceiling]  # the hand-wired vehicles beside the evolved figures
