"""The optimisers an experiment can run (`optimiser.algorithm`), each one entry of a registry.

An entry wraps a `pde.baselines.Algorithm` (pure init / step functions, written for one run and vmapped over
repeats) with what the experiment needs: its tunables read from the optimiser config (a pytree, traced: changing
a rate never recompiles), a check of the config, and the name reports print. Adding an algorithm is one file
with an `Algorithm` and one `register(AlgorithmEntry(...))`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import pde
from mjx_khepera.config import ConfigError, ExperimentConfig, OptimiserConfig
from mjx_khepera.registry import Registry
from pde import baselines
from pde.params import PARENT_SELECTIONS


def _evaluated(state: Any, evaluated: pde.MaskedNetwork, objectives: Any) -> tuple[pde.MaskedNetwork, Any]:
    del state
    return evaluated, objectives


@dataclasses.dataclass(frozen=True)
class AlgorithmEntry:
    """name: `optimiser.algorithm`; algorithm: its pure functions; params_from(optimiser) -> its tunables;
    check(optimiser, path) raises ConfigError for settings it cannot run; label: the reports' name;
    population_of(state, evaluated, objectives) -> (population, objectives): the run's population after a
    generation, the members to test, from an `Evolution`'s state, evaluated members and their objectives (every
    leaf with the leading repeat axis): the evaluated members for most algorithms; for NSGA-II, whose evaluated
    members are offspring still to be judged, its survivors."""

    name: str
    algorithm: baselines.Algorithm
    params_from: Callable[[OptimiserConfig], Any]
    label: str
    check: Callable[[OptimiserConfig, str], None] = lambda optimiser, path: None
    population_of: Callable[[Any, pde.MaskedNetwork, Any], tuple[pde.MaskedNetwork, Any]] = _evaluated


ALGORITHMS = Registry("algorithm", "optimiser.algorithm", AlgorithmEntry)
register = ALGORITHMS.register  # register(AlgorithmEntry(...)); replace=True to replace a registered one
get = ALGORITHMS.lookup  # get(name): the entry, or a ConfigError naming the key and the known algorithms


def algorithm_of(cfg: ExperimentConfig) -> AlgorithmEntry:
    return get(cfg.optimiser.algorithm)


def _even_population(optimiser: OptimiserConfig, path: str) -> None:
    if optimiser.population % 2:
        raise ConfigError(f"{path}.population: ES uses antithetic pairs, so it must be even")


def _pde_params(optimiser: OptimiserConfig) -> pde.PDEParams:
    o = optimiser
    selection = PARENT_SELECTIONS.index(o.parent_selection)
    return pde.PDEParams(o.crossover_rate, o.mutation_rate, o.max_parent_fraction, o.min_hidden, selection)


register(AlgorithmEntry("pde", baselines.PDE, _pde_params, "PDE-EMO"))
register(
    AlgorithmEntry(
        "es",
        baselines.ES,
        lambda o: baselines.ESParams(o.es_sigma, o.es_learning_rate, o.es_weight_decay),
        "OpenAI-ES (baseline)",
        _even_population,
    )
)
register(
    AlgorithmEntry(
        "weighted_de",
        baselines.WEIGHTED_DE,
        lambda o: baselines.WeightedDEParams(
            o.hidden_weight, o.crossover_rate, o.mutation_rate, o.max_parent_fraction, o.min_hidden
        ),
        "weighted-sum DE (baseline)",
    )
)


def _nsga2_params(optimiser: OptimiserConfig) -> baselines.NSGA2Params:
    """pymoo's NSGA2 defaults, with the optimiser's bound, crossover, mutation index, tournament and min_hidden
    (floats as floats, so an integer in a YAML file gives the same traced dtypes and no new compile)."""
    o, bound = optimiser, float(optimiser.nsga2_weight_bound)
    return baselines.NSGA2Params(
        low=-bound,
        high=bound,
        crossover_prob=float(o.nsga2_crossover_prob),
        crossover_eta=float(o.nsga2_crossover_eta),
        mutation_eta=float(o.nsga2_mutation_eta),
        tournament=baselines.nsga2.TOURNAMENTS.index(o.nsga2_tournament),
        min_hidden=int(o.min_hidden),
    )


# NSGA-II on the same genome, objectives and budget: P offspring evaluated a generation, (P + P) survival.
register(
    AlgorithmEntry(
        "nsga2",
        baselines.NSGA2,
        _nsga2_params,
        "NSGA-II (baseline)",
        population_of=lambda state, evaluated, objectives: baselines.nsga2.survivors(state),
    )
)


def _evosax_installed(open_es: bool):
    def check(optimiser: OptimiserConfig, path: str) -> None:
        try:
            baselines.library.evosax_module()
        except ImportError as error:
            raise ConfigError(f"{path}.algorithm: {optimiser.algorithm} {error}") from None
        if open_es:
            _even_population(optimiser, path)

    return check


# evosax's implementations (an optional extra) on the same genome and budget; es_sigma is each one's initial
# search width and es_learning_rate OpenAI-ES's Adam step, so evosax_open_es with the defaults is our es.
for _name, _label in (("open_es", "OpenAI-ES"), ("cma_es", "CMA-ES"), ("snes", "SNES")):
    register(
        AlgorithmEntry(
            f"evosax_{_name}",
            baselines.EVOSAX[_name],
            lambda o: baselines.LibraryESParams(o.es_sigma, o.es_learning_rate),
            f"evosax {_label} (baseline)",
            _evosax_installed(_name == "open_es"),
        )
    )
