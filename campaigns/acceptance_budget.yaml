description: >
  The acceptance rule at equal evaluations (results/ablation/notes.md, addendum of 2026-12-24, declared before its
  runs): every child placed, for as many generations as PDE's acceptance "dominates" spends in evaluations (477
  for phototaxis, 479 for RF, instead of 100), on the study's 50 selection repeats (seeds 700-749, paired with
  results/ablation/*_dominates), everything else at today's defaults. Reported beside the dominates rows, never
  adopted. Commit both folders into results/ablation/.
steps:
  - name: phototaxis_budget
    run: configs/phototaxis.yaml
    set: [name=phototaxis_budget, seed=700, optimiser.repeats=50, "evaluation.robustness=[]",
          optimiser.params.acceptance=every_child, optimiser.generations=477]
  - name: rf_localization_budget
    run: configs/rf_localization.yaml
    set: [name=rf_localization_budget, seed=700, optimiser.repeats=50,
          optimiser.params.acceptance=every_child, optimiser.generations=479]
  - name: comparison
    compare: [phototaxis_budget, rf_localization_budget]
