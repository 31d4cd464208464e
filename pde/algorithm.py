"""The interface every optimiser meets: pure functions of fixed shapes and a NamedTuple of tunables with their
defaults (as evosax's strategies have, though evosax splits a step into ask and tell), written for one run and
vmapped over repeats (leading axis) by the caller:

    state, population = algorithm.init(key, population, params)
    state, population, info = algorithm.step(key, state, population, objectives, params)

`init` takes the P-member initial population (Chin & Teo 2008, step 2.0) and returns the first one to evaluate;
`step` takes the evaluated population with its (P, 2) objectives TO MINIMISE (-fitness, hidden units) and returns
the next one. State and info are the algorithm's own pytrees of arrays (no keys). Three more functions, each with
a default that fits most algorithms, say what a caller needs beyond the step:

- `population_of(state, evaluated, objectives) -> (population, objectives)`: the run's population, the members to
  test (default: the evaluated ones; NSGA-II: its survivors; PDE: the evaluated ones with vacant slots NaN);
- `log(info, objectives) -> StepLog`: what a generation's log records of the step (default: no evaluations of its
  own, every slot a member);
- `evaluates(params) -> bool`: whether a step with these params scores candidates of its own (PDE's acceptance
  "dominates"); it then also takes `evaluate=` (`pde.breeding.EvaluateFn`), which scores a population of children on
  the run's own episodes, and `rounds_per_call=` (static: how many such populations one call of `evaluate`,
  vmapped, scores at once).

`default_params()` is the params NamedTuple at its defaults; an experiment sets fields of it by name
(`optimiser.params`). `PDE` is the elitist PDE-EMO (Abbass, Sarker & Newton 2001) in this shape.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

from pde.emo import Placement, full_placement, members_only
from pde.emo import step as pde_step
from pde.genome import MaskedNetwork
from pde.params import ACCEPTANCES, PDEParams


class StepLog(NamedTuple):
    """What a generation's log records of one step, beside the population's objectives.

    evaluations: () int32, candidates the step scored itself (beyond the evaluation of its population).
    members: (P,) bool, the evaluated slots that held members (all but those PDE's acceptance left vacant).
    """

    evaluations: jax.Array
    members: jax.Array


def evaluated_members(state: Any, evaluated: Any, objectives: jax.Array) -> tuple[Any, jax.Array]:
    """The run's population is the one just evaluated (most algorithms)."""
    del state
    return evaluated, objectives


def no_step_log(info: Any, objectives: jax.Array) -> StepLog:
    """A step that scores nothing itself and leaves no slot empty."""
    del info
    return StepLog(jnp.int32(0), jnp.ones(objectives.shape[:1], bool))


def never_evaluates(params: Any) -> bool:
    del params
    return False


class Algorithm(NamedTuple):
    """init(key, population, params) -> (state, population); step(key, state, population, objectives, params)
    -> (state, population, info); default_params() -> the algorithm's params NamedTuple with its defaults; and
    population_of, log and evaluates (the module's docstring)."""

    init: Callable[..., tuple[Any, MaskedNetwork]]
    step: Callable[..., tuple[Any, MaskedNetwork, Any]]
    default_params: Callable[[], Any]
    population_of: Callable[[Any, Any, jax.Array], tuple[Any, jax.Array]] = evaluated_members
    log: Callable[[Any, jax.Array], StepLog] = no_step_log
    evaluates: Callable[[Any], bool] = never_evaluates


class PDEState(NamedTuple):
    """What the elitist PDE-EMO keeps beyond its population: which slots of the population to evaluate hold
    members (`pde.emo.Placement`), and which slots of the one last evaluated did (`members`, (P,) bool)."""

    placement: Placement
    members: jax.Array


def _pde_init(key: jax.Array, population: MaskedNetwork, params: PDEParams) -> tuple[PDEState, MaskedNetwork]:
    del key, params
    num_members = jax.tree.leaves(population)[0].shape[0]
    return PDEState(full_placement(num_members), jnp.ones((num_members,), bool)), population


def _pde_step(
    key: jax.Array,
    state: PDEState,
    population: MaskedNetwork,
    objectives: jax.Array,
    params: PDEParams,
    evaluate=None,
    rounds_per_call: int = 1,
):
    """`pde.step` with the paper's operator (following `params`), as an `Algorithm` step; info is `pde.StepInfo`."""
    population, info = pde_step(
        key,
        population,
        objectives,
        params,
        evaluate=evaluate,
        placement=state.placement,
        rounds_per_call=rounds_per_call,
    )
    return PDEState(info.placement, info.members), population, info


def _pde_members(state: PDEState, evaluated: MaskedNetwork, objectives: jax.Array) -> tuple[MaskedNetwork, jax.Array]:
    """The last evaluated population with its vacant slots' objectives NaN (no member there: never tested)."""
    return evaluated, members_only(objectives, state.members)


def _pde_log(info, objectives: jax.Array) -> StepLog:
    """The children the refill rounds scored, and the slots left vacant (`pde.StepInfo`)."""
    del objectives
    return StepLog(info.evaluations, info.members)


def _pde_evaluates(params: PDEParams) -> bool:
    """Whether these params' step scores children of its own (acceptance "dominates")."""
    return int(params.acceptance) == ACCEPTANCES.index("dominates")


PDE = Algorithm(_pde_init, _pde_step, PDEParams, _pde_members, _pde_log, _pde_evaluates)
