"""Baselines for the elitist PDE-EMO, behind one interface so an experiment can swap them.

Does the Pareto approach earn its keep (Chin & Teo 2008, Sections I, III), and does PDE's own way of being
Pareto? Baselines on the same `MaskedNetwork` genome, population size and evaluation budget (P evaluations a
generation):
- `es`: OpenAI-ES (Salimans et al. 2017) on the behaviour fitness alone, all hidden units on;
- `weighted_de`: PDE's operator with a weighted-sum selection, fitness - weight * hidden units;
- `library`: evosax's OpenAI-ES, CMA-ES and SNES (optional; evosax is imported on first use);
- `nsga2`: NSGA-II (Deb et al. 2002) on the same two objectives, as pymoo 0.6's NSGA2 runs it.

Every algorithm, `PDE` included, is a `pde.algorithm.Algorithm` (its module says the interface).
`es.best(state)` / `weighted_de.best(state)` give a baseline's current best network; `nsga2.survivors(state)` its
population (the members `step` hands out are offspring still to be judged).
"""

from __future__ import annotations

from pde.algorithm import PDE, Algorithm, PDEState
from pde.baselines import es, library, nsga2, weighted_de
from pde.baselines.es import ESInfo, ESParams, ESState, centred_ranks
from pde.baselines.library import LibraryESParams
from pde.baselines.nsga2 import NSGA2Info, NSGA2Params, NSGA2State
from pde.baselines.weighted_de import WeightedDEInfo, WeightedDEParams, WeightedDEState, weighted_scores

ES = Algorithm(es.init, es.step, ESParams)
WEIGHTED_DE = Algorithm(weighted_de.init, weighted_de.step, WeightedDEParams)
NSGA2 = Algorithm(nsga2.init, nsga2.step, NSGA2Params, population_of=nsga2.population_of)
EVOSAX = {name: Algorithm(*library.make(name), LibraryESParams) for name in library.STRATEGIES}

__all__ = [
    "ES",
    "EVOSAX",
    "NSGA2",
    "PDE",
    "WEIGHTED_DE",
    "Algorithm",
    "ESInfo",
    "ESParams",
    "ESState",
    "LibraryESParams",
    "NSGA2Info",
    "NSGA2Params",
    "NSGA2State",
    "PDEState",
    "WeightedDEInfo",
    "WeightedDEParams",
    "WeightedDEState",
    "centred_ranks",
    "es",
    "library",
    "nsga2",
    "weighted_de",
    "weighted_scores",
]
