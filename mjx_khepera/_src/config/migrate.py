"""Earlier configs read as today's: every config.json written before `optimiser.params` held the algorithms'
settings as flat optimiser keys, and earlier validity sections a fixed penetration bound."""

from __future__ import annotations

from mjx_khepera._src.config.checks import ConfigError
from mjx_khepera._src.config.experiment_sections import OptimiserConfig

# The flat optimiser keys of earlier configs (every config.json written before `optimiser.params`), as the
# built-in algorithms' params fields; a flat key the run's algorithm does not use is dropped (it was ignored).
# nsga2_weight_bound B stands for NSGA2Params low = -B, high = B.
_ES_FAMILY = ("es", "evosax_open_es", "evosax_cma_es", "evosax_snes")
LEGACY_PARAMS = {
    "crossover_rate": {"pde": "crossover_rate", "weighted_de": "crossover_rate"},
    "mutation_rate": {"pde": "mutation_rate", "weighted_de": "mutation_rate"},
    "max_parent_fraction": {"pde": "max_parent_fraction", "weighted_de": "elite_fraction"},
    "parent_selection": {"pde": "parent_selection"},
    "hidden_weight": {"weighted_de": "weight"},
    "es_sigma": dict.fromkeys(_ES_FAMILY, "sigma"),
    "es_learning_rate": dict.fromkeys(_ES_FAMILY, "learning_rate"),
    "es_weight_decay": {"es": "weight_decay"},
    "nsga2_weight_bound": {"nsga2": "low, high"},
    "nsga2_crossover_prob": {"nsga2": "crossover_prob"},
    "nsga2_crossover_eta": {"nsga2": "crossover_eta"},
    "nsga2_mutation_eta": {"nsga2": "mutation_eta"},
    "nsga2_tournament": {"nsga2": "tournament"},
}


def migrate(data: dict) -> dict:
    """Plain config data with every flat optimiser key of earlier configs (and of sweep entries, as
    "optimiser.KEY") moved under optimiser.params, as the algorithm's field, and without earlier configs' fixed
    validity.max_penetration_m (3 mm; the bound is now validity.max_penetration_steps of the run's drive)."""
    validity = data.get("validity")
    if isinstance(validity, dict) and "max_penetration_m" in validity:
        data = {**data, "validity": {k: v for k, v in validity.items() if k != "max_penetration_m"}}
    optimiser = data.get("optimiser")
    if not isinstance(optimiser, dict):
        return data
    algorithm = optimiser.get("algorithm", OptimiserConfig.algorithm)
    params = optimiser.get("params", {})
    if set(optimiser) & set(LEGACY_PARAMS) and isinstance(params, dict):
        params = dict(params)
        for old in [key for key in optimiser if key in LEGACY_PARAMS]:
            _move(old, optimiser[old], algorithm, params)
        optimiser = {k: v for k, v in optimiser.items() if k not in LEGACY_PARAMS} | {"params": params}
    sweep = data.get("sweep")
    if isinstance(sweep, (list, tuple)):
        sweep = [_migrate_entry(entry, algorithm) if isinstance(entry, dict) else entry for entry in sweep]
    return {**data, "optimiser": optimiser} | ({"sweep": sweep} if "sweep" in data else {})


def _migrate_entry(entry: dict, algorithm: str) -> dict:
    out, params = {}, {}
    for key, value in entry.items():
        old = key.removeprefix("optimiser.")
        if old in LEGACY_PARAMS and key != old:
            _move(old, value, algorithm, params)
        else:
            out[key] = value
    return out | {f"optimiser.params.{name}": value for name, value in params.items()}


def _move(old: str, value: object, algorithm: str, params: dict) -> None:
    new = LEGACY_PARAMS[old].get(algorithm)
    if new is None:
        return
    if new == "low, high":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"optimiser.{old}: a number (now optimiser.params.low and high), got {value!r}")
        moved = {"low": -value, "high": value}
    else:
        moved = {new: value}
    for name, v in moved.items():
        if name in params and params[name] != v:
            raise ConfigError(
                f"optimiser.{old}: the old name of optimiser.params.{name}, which is set too; keep that one"
            )
        params[name] = v
