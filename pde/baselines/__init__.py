"""Baselines for the elitist PDE-EMO, behind one interface so an experiment can swap them.

Does the Pareto approach earn its keep (Chin & Teo 2008, Sections I, III), and does PDE's own way of being
Pareto? Baselines on the same `MaskedNetwork` genome, population size and evaluation budget (P evaluations a
generation):
- `es`: OpenAI-ES (Salimans et al. 2017) on the behaviour fitness alone, all hidden units on;
- `weighted_de`: PDE's operator with a weighted-sum selection, fitness - weight * hidden units;
- `library`: evosax's OpenAI-ES, CMA-ES and SNES (optional; evosax is imported on first use);
- `nsga2`: NSGA-II (Deb et al. 2002) on the same two objectives, as pymoo 0.6's NSGA2 runs it.

Every algorithm, `PDE` included, is an `Algorithm` of pure functions of fixed shapes, written for one run and
vmapped over repeats (leading axis) by the caller:
    state, population = algorithm.init(key, population, params)
    state, population, info = algorithm.step(key, state, population, objectives, params)
`init` takes the P-member initial population (the paper's step 2.0) and returns the first one to evaluate;
`step` takes the evaluated population with its (P, 2) objectives TO MINIMISE (-fitness, hidden units) and returns
the next one. State and info are NamedTuples of arrays (no keys); every info has `num_parents`, () int32.
`es.best(state)` / `weighted_de.best(state)` give a baseline's current best network; `nsga2.survivors(state)` its
population (the members `step` hands out are offspring still to be judged).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import jax

from pde.baselines import es, library, nsga2, weighted_de
from pde.baselines.es import ESInfo, ESParams, ESState, centred_ranks
from pde.baselines.library import LibraryESParams
from pde.baselines.nsga2 import NSGA2Info, NSGA2Params, NSGA2State
from pde.baselines.weighted_de import WeightedDEInfo, WeightedDEParams, WeightedDEState, weighted_scores
from pde.emo import step as pde_step
from pde.genome import MaskedNetwork
from pde.params import PDEParams


class Algorithm(NamedTuple):
    """init(key, population, params) -> (state, population); step(key, state, population, objectives, params)
    -> (state, population, info); default_params() -> the algorithm's params pytree with its defaults."""

    init: Callable[..., tuple[Any, MaskedNetwork]]
    step: Callable[..., tuple[Any, MaskedNetwork, Any]]
    default_params: Callable[[], Any]


class PDEState(NamedTuple):
    """The elitist PDE-EMO keeps nothing beyond its population: an empty state."""


def _pde_init(key: jax.Array, population: MaskedNetwork, params: PDEParams) -> tuple[PDEState, MaskedNetwork]:
    del key, params
    return PDEState(), population


def _pde_step(key: jax.Array, state: PDEState, population: MaskedNetwork, objectives: jax.Array, params: PDEParams):
    """`pde.step` with the paper's operator (following `params`), as an `Algorithm` step; info is `pde.StepInfo`."""
    population, info = pde_step(key, population, objectives, params)
    return state, population, info


PDE = Algorithm(_pde_init, _pde_step, PDEParams)
ES = Algorithm(es.init, es.step, ESParams)
WEIGHTED_DE = Algorithm(weighted_de.init, weighted_de.step, WeightedDEParams)
NSGA2 = Algorithm(nsga2.init, nsga2.step, NSGA2Params)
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
