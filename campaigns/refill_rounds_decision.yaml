description: >
  PDE's refill rounds scored four to a rollout (optimiser.refill_rounds_per_call 4) against one, decided as a change
  of results (results/ablation/notes.md, addendum of 2026-12-24 12:00 UTC, declared before its runs): both paper
  experiments at today's defaults, 50 repeats each on the selection seeds 800-849 (never used before), the same
  initial populations for both values (paired); phototaxis on Table 4 alone (robustness tests off), RF on every
  table. Then the table of both. Commit the folders into results/ablation/ and the table as
  results/ablation/refill_rounds.md.
steps:
  - name: phototaxis_rounds1
    run: configs/phototaxis.yaml
    set: [name=phototaxis_rounds1, seed=800, optimiser.repeats=50, "evaluation.robustness=[]"]
  - name: phototaxis_rounds4
    run: configs/phototaxis.yaml
    set: [name=phototaxis_rounds4, seed=800, optimiser.repeats=50, "evaluation.robustness=[]",
          optimiser.refill_rounds_per_call=4]
  - name: rf_localization_rounds1
    run: configs/rf_localization.yaml
    set: [name=rf_localization_rounds1, seed=800, optimiser.repeats=50]
  - name: rf_localization_rounds4
    run: configs/rf_localization.yaml
    set: [name=rf_localization_rounds4, seed=800, optimiser.repeats=50, optimiser.refill_rounds_per_call=4]
  - name: refill_rounds
    ablation: [phototaxis_rounds1, rf_localization_rounds1, phototaxis_rounds4, rf_localization_rounds4]
