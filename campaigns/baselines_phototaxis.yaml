description: >
  PDE-EMO against the baselines in phototaxis at the adopted defaults, the same settings, generations and population
  (PDE-EMO's acceptance scores about 4.6 times the evaluations: the table's evaluations column) and held-out seeds
  6000-6009 (the configs'), at today's defaults: NSGA-II (pymoo 0.6's NSGA2, in JAX), weighted-sum DE (fitness minus 0.01 per hidden
  unit), OpenAI-ES, and evosax's OpenAI-ES, CMA-ES and SNES (each from its own defaults); then the comparison
  table (mjx-khepera compare). PDE-EMO's run is the paper config's, as in the heldout campaign.
steps:
  - name: phototaxis
    run: configs/phototaxis.yaml
  - name: phototaxis_nsga2
    run: configs/phototaxis.yaml
    set: [name=phototaxis_nsga2, optimiser.algorithm=nsga2, "optimiser.params={}"]
  - name: phototaxis_weighted_de
    run: configs/phototaxis.yaml
    set: [name=phototaxis_weighted_de, optimiser.algorithm=weighted_de, "optimiser.params={weight: 0.01}"]
  - name: phototaxis_es
    run: configs/phototaxis.yaml
    set: [name=phototaxis_es, optimiser.algorithm=es, "optimiser.params={}"]
  - name: phototaxis_evosax_open_es
    run: configs/phototaxis.yaml
    set: [name=phototaxis_evosax_open_es, optimiser.algorithm=evosax_open_es, "optimiser.params={}"]
  - name: phototaxis_evosax_cma_es
    run: configs/phototaxis.yaml
    set: [name=phototaxis_evosax_cma_es, optimiser.algorithm=evosax_cma_es, "optimiser.params={}"]
  - name: phototaxis_evosax_snes
    run: configs/phototaxis.yaml
    set: [name=phototaxis_evosax_snes, optimiser.algorithm=evosax_snes, "optimiser.params={}"]
  - name: comparison
    compare: [phototaxis, phototaxis_nsga2, phototaxis_weighted_de, phototaxis_es, phototaxis_evosax_open_es, phototaxis_evosax_cma_es, phototaxis_evosax_snes]
