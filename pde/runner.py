"""Generations of the elitist PDE-EMO in a `lax.scan` (Chin & Teo 2008, Section III, steps 3.0-5.0).

Generic over the genome and the problem: `evaluate_fn(key, population) -> (pop, m)` objectives TO MINIMISE.
Every member, elites included, is re-evaluated each generation (step 3.1 evaluates the whole population,
which matters when the evaluation is noisy); a deterministic problem simply gives the elites the same values.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import jax
import jax.numpy as jnp

from pde.emo import Placement, full_placement, judged, members_only, step
from pde.params import PDEParams
from pde.pareto import hypervolume, nondominated_mask
from pde.variation import VariationFn

EvaluateFn = Callable[[jax.Array, object], jax.Array]


def _within_step(evaluate_fn: EvaluateFn):
    """`evaluate_fn` as the step's refill rounds call it (a problem without episodes has none to replay)."""
    return lambda key, population, episodes_of: evaluate_fn(key, population)


class RunState(NamedTuple):
    """key: PRNG key for the next generation; population and its (pop, m) objectives; generation: () int32;
    placement: which slots hold members (`pde.emo.Placement`: all but those PDE's acceptance left vacant)."""

    key: jax.Array
    population: object
    objectives: jax.Array
    generation: jax.Array
    placement: Placement


class RunHistory(NamedTuple):
    """Per generation, after its children are evaluated: hypervolume (NaN without a reference point),
    the size of the first front, and the size of the parent set the step used."""

    hypervolume: jax.Array
    front_size: jax.Array
    num_parents: jax.Array


class RunResult(NamedTuple):
    """The final population, its (pop, m) objectives (NaN in a slot PDE's acceptance left without a member), and
    the per-generation `RunHistory`."""

    population: object
    objectives: jax.Array
    history: RunHistory


def init_state(key: jax.Array, population: object, evaluate_fn: EvaluateFn) -> RunState:
    """Evaluate the initial population (step 2.0 made it) and start the generation count at 0."""
    key, k_eval = jax.random.split(key)
    objectives = evaluate_fn(k_eval, population)
    return RunState(key, population, objectives, jnp.int32(0), full_placement(objectives.shape[0]))


def advance(
    state: RunState,
    evaluate_fn: EvaluateFn,
    params: PDEParams | None = None,
    num_generations: int = 100,
    variation_fn: VariationFn | None = None,
    reference: jax.Array | None = None,
    bounds: tuple[float, float] | None = None,
) -> tuple[RunState, RunHistory]:
    """`num_generations` (static) steps, each followed by the evaluation of the new population; params, variation
    and bounds default as `pde.step`'s."""

    def generation(carry: RunState, _) -> tuple[RunState, RunHistory]:
        key, k_step, k_eval = jax.random.split(carry.key, 3)
        population, info = step(
            k_step,
            carry.population,
            carry.objectives,
            params,
            variation_fn,
            bounds,
            _within_step(evaluate_fn),
            carry.placement,
        )
        objectives = evaluate_fn(k_eval, population)
        members = members_only(objectives, judged(objectives, info.placement, params or PDEParams()))
        front = nondominated_mask(members)
        if reference is None:
            volume = jnp.full((), jnp.nan, objectives.dtype)
        else:
            volume = hypervolume(members, reference, front)
        record = RunHistory(volume, jnp.sum(front).astype(jnp.int32), info.num_parents)
        return RunState(key, population, objectives, carry.generation + 1, info.placement), record

    return jax.lax.scan(generation, state, None, length=num_generations)


def run(
    key: jax.Array,
    init_population: object,
    evaluate_fn: EvaluateFn,
    params: PDEParams | None = None,
    num_generations: int = 100,
    variation_fn: VariationFn | None = None,
    reference: jax.Array | None = None,
    bounds: tuple[float, float] | None = None,
) -> RunResult:
    """Evaluate `init_population`, then `num_generations` PDE generations (default: the paper's 100); params,
    variation and bounds default as `pde.step`'s (a real-vector population needs bounds, e.g. a problem's
    (low, high), or a variation_fn). Jittable with `evaluate_fn`, `num_generations` and `variation_fn` static,
    and vmappable over keys (runs)."""
    state = init_state(key, init_population, evaluate_fn)
    state, history = advance(state, evaluate_fn, params, num_generations, variation_fn, reference, bounds)
    members = judged(state.objectives, state.placement, params or PDEParams())
    return RunResult(state.population, members_only(state.objectives, members), history)
