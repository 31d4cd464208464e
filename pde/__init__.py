"""pde: the elitist Pareto Differential Evolution (Abbass, Sarker and Newton, CEC 2001) in JAX.

The optimiser of Chin & Teo (2008), Section III, as pure jittable functions of fixed shapes:
`step` is one generation, `run` a `lax.scan` of them. Objectives are always TO MINIMISE.
"""

from typing import TYPE_CHECKING

from pde.lazy import attach
from pde.params import PDEParams

if TYPE_CHECKING:
    from pde.emo import StepInfo, default_variation, select_parents, step
    from pde.genome import (
        MaskedNetwork,
        hidden_units_used,
        init_masked_network,
        init_population,
        init_real_population,
        repair_min_hidden,
    )
    from pde.pareto import (
        domination_matrix,
        extreme_layers,
        first_occurrence_mask,
        global_front_mask,
        hypervolume,
        nondominated_mask,
        nondominated_ranks,
    )
    from pde.runner import RunHistory, RunResult, RunState, advance, init_state, run
    from pde.variation import masked_network_child, masked_network_variation, real_vector_child, real_vector_variation

# Everything but the parameters imports JAX: it loads on first use.
__getattr__, __dir__ = attach(
    __name__,
    {
        "StepInfo": "pde.emo",
        "default_variation": "pde.emo",
        "select_parents": "pde.emo",
        "step": "pde.emo",
        "MaskedNetwork": "pde.genome",
        "hidden_units_used": "pde.genome",
        "init_masked_network": "pde.genome",
        "init_population": "pde.genome",
        "init_real_population": "pde.genome",
        "repair_min_hidden": "pde.genome",
        "domination_matrix": "pde.pareto",
        "extreme_layers": "pde.pareto",
        "first_occurrence_mask": "pde.pareto",
        "global_front_mask": "pde.pareto",
        "hypervolume": "pde.pareto",
        "nondominated_mask": "pde.pareto",
        "nondominated_ranks": "pde.pareto",
        "RunHistory": "pde.runner",
        "RunResult": "pde.runner",
        "RunState": "pde.runner",
        "advance": "pde.runner",
        "init_state": "pde.runner",
        "run": "pde.runner",
        "masked_network_child": "pde.variation",
        "masked_network_variation": "pde.variation",
        "real_vector_child": "pde.variation",
        "real_vector_variation": "pde.variation",
    },
)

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
