"""The optimisers an experiment can run (`optimiser.algorithm`), each one entry of a registry.

An entry wraps a `pde.algorithm.Algorithm` (pure init / step functions and a defaults NamedTuple, written for one
run and vmapped over repeats) with what the experiment needs: its params built from `optimiser.params` by keyword
over the defaults (a pytree, traced: changing a rate never recompiles), the bounds of those params, any check of the
rest of the config, and the name reports print. Adding an algorithm is one file with an `Algorithm` and one
`register(AlgorithmEntry(...))`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from typing import Any, NamedTuple

from mjx_khepera._src.config import ConfigError, ExperimentConfig, OptimiserConfig
from mjx_khepera._src.registry import Registry
from pde import baselines
from pde.algorithm import PDE, Algorithm
from pde.params import ACCEPTANCES, ON_BOUND, PARENT_SELECTIONS, TRIAL_EPISODES

# The bounds a param may be held to (`AlgorithmEntry.bounds`), each a test and the words of its error.
BOUNDS = {
    "unit": (lambda v: 0.0 <= v <= 1.0, "must be in [0, 1]"),
    "positive": (lambda v: 0.0 < v < math.inf, "must be a positive number"),
    "non_negative": (lambda v: 0.0 <= v < math.inf, "must be a number >= 0"),
}


@dataclasses.dataclass(frozen=True)
class AlgorithmEntry:
    """name: `optimiser.algorithm`; algorithm: its pure functions and defaults; label: the reports' name.
    choices: for an int-coded param, the names a config gives it by (index = code); bounds: param -> a key of
    BOUNDS; check(optimiser, params, path) raises ConfigError for settings it cannot run. What the run needs of
    the algorithm beyond its step (the population to test, the log, its own evaluations) is the algorithm's own
    (`pde.algorithm.Algorithm`)."""

    name: str
    algorithm: Algorithm
    label: str
    choices: Mapping[str, tuple[str, ...]] = dataclasses.field(default_factory=dict)
    bounds: Mapping[str, str] = dataclasses.field(default_factory=dict)
    check: Callable[[OptimiserConfig, Any, str], None] = lambda optimiser, params, path: None

    def fields(self) -> tuple[str, ...]:
        """The params a config may set: every field of the defaults but min_hidden (optimiser.min_hidden)."""
        return tuple(f for f in self.algorithm.default_params()._fields if f != "min_hidden")

    def params(self, optimiser: OptimiserConfig, path: str = "optimiser") -> NamedTuple:
        """The defaults with `optimiser.params` by keyword, each of its default's type (a name for a choice), and
        min_hidden from `optimiser.min_hidden`; a ConfigError names a field it lacks or a value out of bounds."""
        defaults = self.algorithm.default_params()
        if "min_hidden" in optimiser.params:
            raise ConfigError(f"{path}.params.min_hidden: set {path}.min_hidden (the initial population's too)")
        unknown = sorted(set(optimiser.params) - set(self.fields()))
        if unknown:
            raise ConfigError(  # a config written for another algorithm (the paper's set PDE's rates) hits this
                f"{path}.params: {unknown} not a param of {self.name}; it has {list(self.fields())} "
                f"(--set '{path}.params={{}}' starts from {self.name}'s defaults)"
            )
        values = {k: self._typed(k, v, getattr(defaults, k), f"{path}.params.{k}") for k, v in optimiser.params.items()}
        if "min_hidden" in defaults._fields:
            values["min_hidden"] = optimiser.min_hidden
        params = defaults._replace(**values)
        for name, bound in self.bounds.items():
            test, words = BOUNDS[bound]
            if not test(getattr(params, name)):  # False for NaN too
                raise ConfigError(f"{path}.params.{name}: {words}, got {getattr(params, name)}")
        self.check(optimiser, params, path)
        return params

    def _typed(self, name: str, value: Any, default: Any, path: str) -> Any:
        """`value` as the type of its default (floats as floats, so an integer in YAML gives the same traced
        dtype and no new compile); a choice's name as its code."""
        if name in self.choices:
            if value not in self.choices[name]:
                raise ConfigError(f"{path}: {value!r} is not one of {list(self.choices[name])}")
            return self.choices[name].index(value)
        kind = type(default)
        number = isinstance(value, (int, float)) and not isinstance(value, bool)
        if kind is bool and isinstance(value, bool) or kind is int and number and isinstance(value, int):
            return value
        if kind is float and number:
            return float(value)
        raise ConfigError(f"{path}: expected {kind.__name__} (as the default {default!r}), got {value!r}")

    def named(self, params: NamedTuple) -> dict[str, Any]:
        """The params as a config gives them (`optimiser.params`): every field but min_hidden, choices by name."""
        return {
            k: self.choices[k][v] if k in self.choices else v for k, v in params._asdict().items() if k != "min_hidden"
        }

    def describe(self, params: NamedTuple) -> str:
        """The params as words for reports: "name value, ..."."""
        return ", ".join(f"{k} {v}" for k, v in self.named(params).items())


def check_entry(entry: AlgorithmEntry) -> None:
    """A TypeError or ValueError naming what a malformed entry gets wrong (before it is ever run)."""
    where = f"register: algorithm {entry.name!r}"
    algorithm = entry.algorithm
    if not isinstance(algorithm, Algorithm):
        raise TypeError(f"{where}: algorithm must be a pde.algorithm.Algorithm(init, step, default_params), "
                        f"got {type(algorithm).__name__}")  # fmt: skip
    for name, f in algorithm._asdict().items():
        if not callable(f):
            raise TypeError(f"{where}: algorithm.{name} must be callable, got {f!r}")
    defaults = algorithm.default_params()
    if not (isinstance(defaults, tuple) and hasattr(defaults, "_fields")):
        raise TypeError(f"{where}: default_params() must return a NamedTuple, got {type(defaults).__name__}")
    if not isinstance(entry.label, str) or not entry.label:
        raise TypeError(f"{where}: label must be a non-empty string, got {entry.label!r}")
    for what, names in (("bounds", entry.bounds), ("choices", entry.choices)):
        unknown = sorted(set(names) - set(defaults._fields))
        if unknown:
            raise ValueError(f"{where}: {what} names {unknown}, not fields of its params {list(defaults._fields)}")
    wrong = {k: v for k, v in entry.bounds.items() if v not in BOUNDS}
    if wrong:
        raise ValueError(f"{where}: bounds {wrong} not among {sorted(BOUNDS)}")
    if not callable(entry.check):
        raise TypeError(f"{where}: check must be callable, got {entry.check!r}")


ALGORITHMS = Registry("algorithm", "optimiser.algorithm", AlgorithmEntry, check_entry)
register = ALGORITHMS.register  # register(AlgorithmEntry(...)); replace=True to replace a registered one
get = ALGORITHMS.lookup  # get(name): the entry, or a ConfigError naming the key and the known algorithms


def algorithm_of(cfg: ExperimentConfig) -> AlgorithmEntry:
    return get(cfg.optimiser.algorithm)


def _even_population(optimiser: OptimiserConfig, params: Any, path: str) -> None:
    if optimiser.population % 2:
        raise ConfigError(f"{path}.population: ES uses antithetic pairs, so it must be even")


def _pde_checks(optimiser: OptimiserConfig, params: Any, path: str) -> None:
    if isinstance(params.min_parents, bool) or not 3 <= params.min_parents <= optimiser.population:
        raise ConfigError(
            f"{path}.params.min_parents: DE needs three parents and a population holds {optimiser.population}; "
            f"give an integer in [3, {optimiser.population}], got {params.min_parents}"
        )
    if isinstance(params.max_rounds, bool) or not 1 <= params.max_rounds <= MAX_REFILL_ROUNDS:
        raise ConfigError(
            f"{path}.params.max_rounds: refill rounds a generation, each one evaluation of the population; give an "
            f"integer in [1, {MAX_REFILL_ROUNDS}], got {params.max_rounds}"
        )


MAX_REFILL_ROUNDS = 100  # each round costs an evaluation of the population: 100 is 100 times step 3.1's cost


UNIT_RATES = {"crossover_rate": "unit", "mutation_rate": "unit"}
register(
    AlgorithmEntry(
        "pde",
        PDE,
        "PDE-EMO",
        choices={
            "parent_selection": PARENT_SELECTIONS,
            "acceptance": ACCEPTANCES,
            "on_bound": ON_BOUND,
            "trial_episodes": TRIAL_EPISODES,
        },
        bounds=UNIT_RATES | {"max_parent_fraction": "unit"},
        check=_pde_checks,
    )
)
# Baselines on the same genome, objectives and budget. OpenAI-ES on fitness alone with every hidden unit on
# (choice: sigma a tenth of the initial weights' scale, Adam at 0.03); weighted-sum DE on fitness - weight *
# hidden units (choice: 0.01, i.e. all 15 units cost 0.15 of fitness).
ES_BOUNDS = {"sigma": "positive", "learning_rate": "positive"}
register(
    AlgorithmEntry(
        "es",
        baselines.ES,
        "OpenAI-ES (baseline)",
        bounds=ES_BOUNDS | {"weight_decay": "non_negative"},
        check=_even_population,
    )
)
register(
    AlgorithmEntry(
        "weighted_de",
        baselines.WEIGHTED_DE,
        "weighted-sum DE (baseline)",
        bounds=UNIT_RATES | {"elite_fraction": "unit", "weight": "non_negative"},
    )
)


def _ordered_bounds(optimiser: OptimiserConfig, params: baselines.NSGA2Params, path: str) -> None:
    if not (math.isfinite(params.low) and math.isfinite(params.high) and params.low < params.high):
        raise ConfigError(f"{path}.params.low, high: finite, low < high, got {params.low}, {params.high}")


# NSGA-II: pymoo 0.6's NSGA2 defaults (SBX prob 0.9 and eta 15, polynomial mutation eta 20; pde.baselines.nsga2
# lists the rest), binary tournaments by Pareto dominance (pymoo) or by "rank" (Deb 2002), the weights and biases
# in [low, high] (choice: +-10, where a logistic unit on inputs of order 1 saturates); P offspring evaluated a
# generation, (P + P) survival.
register(
    AlgorithmEntry(
        "nsga2",
        baselines.NSGA2,
        "NSGA-II (baseline)",
        choices={"tournament": baselines.nsga2.TOURNAMENTS},
        bounds={"crossover_prob": "unit", "crossover_var_prob": "unit", "mutation_prob": "unit"}
        | {"crossover_eta": "positive", "mutation_eta": "positive"}
        | {"real_mutations": "non_negative", "bit_mutations": "non_negative"},
        check=_ordered_bounds,
    )
)


def _evosax_installed(open_es: bool):
    def check(optimiser: OptimiserConfig, params: Any, path: str) -> None:
        try:
            baselines.library.evosax_module()
        except ImportError as error:
            raise ConfigError(f"{path}.algorithm: {optimiser.algorithm} {error}") from None
        if open_es:
            _even_population(optimiser, params, path)

    return check


# evosax's implementations (an optional extra) on the same genome and budget; sigma is each one's initial search
# width and learning_rate OpenAI-ES's Adam step, so evosax_open_es with the defaults is our es.
for _name, _label in (("open_es", "OpenAI-ES"), ("cma_es", "CMA-ES"), ("snes", "SNES")):
    register(
        AlgorithmEntry(
            f"evosax_{_name}",
            baselines.EVOSAX[_name],
            f"evosax {_label} (baseline)",
            bounds=ES_BOUNDS,
            check=_evosax_installed(_name == "open_es"),
        )
    )
