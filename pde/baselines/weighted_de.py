"""A weighted-sum differential evolution baseline: PDE's own genome and operator, a single-objective selection.

The scalarised alternative the paper argues against (Chin & Teo 2008, Sections I, III): one score
s = fitness - weight * hidden units used, maximised. Everything else is the elitist PDE-EMO's, so only the
selection differs: the same `MaskedNetwork` chromosome, the same child operator (`pde.masked_network_variation`:
crossover alpha1 + N(0,1)(alpha2 - alpha3) per unit, then mutation, then the min_hidden repair), the same
re-evaluation of every member each generation (PDE's step 3.1, so the budget is P evaluations a generation).

Selection (a choice, documented): keep the best N members in their slots as the parents (elitist truncation, a
(N + P - N) scheme), N = max(3, floor(elite_fraction * P)) as PDE caps its parent set (default half: 15 of 30);
fill every other slot with a child of a main parent and two supporting parents, three distinct members of the
parent set drawn at random as PDE draws them. Where PDE keeps its non-dominated members, this keeps the best
scores. Ties in score go to the lower slot (a stable sort).

Objectives come the `pde` way: (P, 2) TO MINIMISE = (-fitness, hidden units). A NaN fitness scores -inf (worst):
NaN members are parents only if fewer than three members are valid, since DE needs three.

Default weight, chosen: 0.01 fitness per hidden unit. Per-step phototaxis fitness lies in [0, 1], so all 15
units cost 0.15, enough to prune units that add nothing, small beside the fitness a working controller gains
(RF-localization fitness lies in [0, 50]: scale the weight with the behaviour's range, e.g. 0.01 x its scale).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from pde.breeding import MIN_PARENTS, breed
from pde.genome import MaskedNetwork
from pde.params import PDEParams
from pde.variation import VariationFn, masked_network_variation


class WeightedDEParams(NamedTuple):
    """weight: fitness units per hidden unit used, in s = fitness - weight * hidden (>= 0).
    crossover_rate, mutation_rate, min_hidden: the child operator's, as `pde.PDEParams` (Table 1: 0.7, 0.01).
    elite_fraction: parents kept, N = max(3, floor(elite_fraction * P)) (PDE's max_parent_fraction).
    """

    weight: float = 0.01
    crossover_rate: float = 0.7
    mutation_rate: float = 0.01
    elite_fraction: float = 0.5
    min_hidden: int = 1

    def variation_params(self) -> PDEParams:
        """The `pde.PDEParams` the child operator reads."""
        return PDEParams(self.crossover_rate, self.mutation_rate, self.elite_fraction, self.min_hidden)


class WeightedDEInfo(NamedTuple):
    """parent_mask: (P,) bool, True for the members kept in their slots. num_parents: () int32 of them.
    scores: (P,) weighted scores of the evaluated population, -inf for NaN fitness."""

    parent_mask: jax.Array
    num_parents: jax.Array
    scores: jax.Array


class WeightedDEState(NamedTuple):
    """best: one `MaskedNetwork`, the highest-scoring member of the last evaluated population (the initial
    member 0 before any step); best_score: () its score (-inf before any step); generation: () int32."""

    best: MaskedNetwork
    best_score: jax.Array
    generation: jax.Array


def weighted_scores(objectives: jax.Array, weight) -> jax.Array:
    """(P, 2) (-fitness, hidden) TO MINIMISE -> (P,) s = fitness - weight * hidden TO MAXIMISE, NaN -> -inf."""
    scores = -objectives[:, 0] - weight * objectives[:, 1]
    return jnp.where(jnp.isnan(scores), -jnp.inf, scores)


def elite_mask(scores: jax.Array, elite_fraction) -> jax.Array:
    """(P,) scores -> (P,) bool: the best N = max(3, floor(elite_fraction * P)) valid members (at least 3)."""
    num_members = scores.shape[0]
    cap = jnp.clip(jnp.floor(jnp.asarray(elite_fraction) * num_members).astype(jnp.int32), MIN_PARENTS, num_members)
    num_kept = jnp.clip(jnp.sum(jnp.isfinite(scores)), MIN_PARENTS, cap)
    position = jnp.argsort(jnp.argsort(-scores, stable=True), stable=True)  # 0 = best
    return position < num_kept


def init(key: jax.Array, population: MaskedNetwork, params: WeightedDEParams) -> tuple[WeightedDEState, MaskedNetwork]:
    """The initial population is evaluated as given (as PDE's); the state starts with no best."""
    del key, params
    first = jax.tree.map(lambda leaf: leaf[0], population)
    return WeightedDEState(first, jnp.full((), -jnp.inf), jnp.int32(0)), population


def step(
    key: jax.Array,
    state: WeightedDEState,
    population: MaskedNetwork,
    objectives: jax.Array,
    params: WeightedDEParams,
    variation_fn: VariationFn | None = None,
) -> tuple[WeightedDEState, MaskedNetwork, WeightedDEInfo]:
    """One generation: `population` (P members) was evaluated to `objectives` (P, 2) TO MINIMISE; keep the
    best N, refill the other slots with children (default operator: PDE's). Returns the next population."""
    num_members = objectives.shape[0]
    if num_members < MIN_PARENTS:
        raise ValueError(f"differential evolution needs at least {MIN_PARENTS} members, got {num_members}")
    variation_fn = masked_network_variation() if variation_fn is None else variation_fn
    scores = weighted_scores(objectives, params.weight)
    parent_mask = elite_mask(scores, params.elite_fraction)

    children, _ = breed(key, population, parent_mask, params.variation_params(), variation_fn)
    top = jnp.argmax(scores)
    new_state = WeightedDEState(
        best=jax.tree.map(lambda leaf: leaf[top], population),
        best_score=scores[top].astype(state.best_score.dtype),
        generation=state.generation + 1,
    )
    info = WeightedDEInfo(parent_mask, jnp.sum(parent_mask).astype(jnp.int32), scores)
    return new_state, children, info


def best(state: WeightedDEState) -> MaskedNetwork:
    """The member of the last evaluated population with the highest weighted score (one network)."""
    return state.best
