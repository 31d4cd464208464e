"""pde: the elitist Pareto Differential Evolution (Abbass, Sarker and Newton, CEC 2001) in JAX.

The optimiser of Chin & Teo (2008), Section III, as pure jittable functions of fixed shapes:
`step` is one generation, `run` a `lax.scan` of them. Objectives are always TO MINIMISE.
"""

import importlib

_EXPORTS = {
    "MaskedNetwork": "pde.genome",
    "PDEParams": "pde.params",
    "RunHistory": "pde.runner",
    "RunResult": "pde.runner",
    "RunState": "pde.runner",
    "StepInfo": "pde.emo",
    "advance": "pde.runner",
    "default_variation": "pde.emo",
    "domination_matrix": "pde.pareto",
    "extreme_layers": "pde.pareto",
    "first_occurrence_mask": "pde.pareto",
    "global_front_mask": "pde.pareto",
    "hidden_units_used": "pde.genome",
    "hypervolume": "pde.pareto",
    "init_masked_network": "pde.genome",
    "init_population": "pde.genome",
    "init_real_population": "pde.genome",
    "init_state": "pde.runner",
    "masked_network_child": "pde.variation",
    "masked_network_variation": "pde.variation",
    "nondominated_mask": "pde.pareto",
    "nondominated_ranks": "pde.pareto",
    "real_vector_child": "pde.variation",
    "real_vector_variation": "pde.variation",
    "repair_min_hidden": "pde.genome",
    "run": "pde.runner",
    "select_parents": "pde.emo",
    "step": "pde.emo",
}

__all__ = [
    "MaskedNetwork",
    "PDEParams",
    "RunHistory",
    "RunResult",
    "RunState",
    "StepInfo",
    "advance",
    "default_variation",
    "domination_matrix",
    "extreme_layers",
    "first_occurrence_mask",
    "global_front_mask",
    "hidden_units_used",
    "hypervolume",
    "init_masked_network",
    "init_population",
    "init_real_population",
    "init_state",
    "masked_network_child",
    "masked_network_variation",
    "nondominated_mask",
    "nondominated_ranks",
    "real_vector_child",
    "real_vector_variation",
    "repair_min_hidden",
    "run",
    "select_parents",
    "step",
]


def __getattr__(name: str):
    """Load the public names on first use (the CLI's --help stays fast: JAX is imported only when needed)."""
    if name not in _EXPORTS:
        raise AttributeError(f"module 'pde' has no attribute {name!r}")
    value = getattr(importlib.import_module(_EXPORTS[name]), name)
    globals()[name] = value
    return value
