"""The children of PDE-EMO's parent set (Chin & Teo 2008, Section III, steps 4.1-4.2, after Abbass, Sarker &
Newton, CEC 2001): each from three distinct random parents, placed in every slot but the parents' (`breed`), or,
under acceptance "dominates", placed only where it dominates its main parent, bred again round after round while a
slot is vacant (`refill`, Abbass's step 2(d)). `pde.emo` explains the readings made.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import jax
import jax.numpy as jnp

from pde.params import ON_BOUND, TRIAL_EPISODES, PDEParams
from pde.pareto import dominates
from pde.variation import VariationFn

MIN_PARENTS = 3  # DE needs a main parent and two supporting ones (step 3.2).
# evaluate(key, population, episodes_of) -> (pop, m) objectives; episodes_of (pop,) int32: for each member, the slot
# whose episodes of the last evaluation it replays (the same starts and noise), -1 for episodes of its own. It may
# carry `rounds`: the same scoring of R rounds in one call, each argument with a leading (R,) axis (`scored_rounds`).
EvaluateFn = Callable[[jax.Array, object, jax.Array], jax.Array]


def sample_parents(key: jax.Array, parent_mask: jax.Array, num_children: int) -> jax.Array:
    """(num_children, 3) slots of (alpha1, alpha2, alpha3): for each child three distinct parents, uniformly
    at random and in random order (the top 3 of i.i.d. uniform scores over the parent set)."""
    scores = jax.random.uniform(key, (num_children, parent_mask.shape[0]))
    return jax.lax.top_k(jnp.where(parent_mask, scores, -1.0), MIN_PARENTS)[1].astype(jnp.int32)


def offspring(
    key: jax.Array, population: object, parent_mask: jax.Array, params: PDEParams, variation_fn: VariationFn
) -> tuple[object, jax.Array]:
    """Step 4.1: one child a slot, each of three distinct random parents (`sample_parents`). Returns the children
    (the population's shapes) and the (pop, 3) parents drawn for each."""
    num_members = parent_mask.shape[0]
    k_parents, k_children = jax.random.split(key)
    indices = sample_parents(k_parents, parent_mask, num_members)
    members = [jax.tree.map(lambda leaf, i=i: leaf[indices[:, i]], population) for i in range(MIN_PARENTS)]
    children = jax.vmap(variation_fn, (0, None, 0, 0, 0))(jax.random.split(k_children, num_members), params, *members)
    return jax.tree.map(lambda old, new: new.astype(old.dtype), population, children), indices


def place(population: object, children: object, where: jax.Array, source: jax.Array | None = None) -> object:
    """`population` with slot s replaced by child `source[s]` (default s) wherever `where[s]`."""
    source = jnp.arange(where.shape[0]) if source is None else source

    def one(old: jax.Array, new: jax.Array) -> jax.Array:
        return jnp.where(where.reshape(where.shape + (1,) * (old.ndim - 1)), new[source], old)

    return jax.tree.map(one, population, children)


def breed(
    key: jax.Array, population: object, parent_mask: jax.Array, params: PDEParams, variation_fn: VariationFn
) -> tuple[object, jax.Array]:
    """Steps 4.1-4.2: the parents stay in their slots, every other slot takes a child of three distinct random
    parents (`sample_parents`). Returns the new population and the (pop, 3) parents drawn for each slot."""
    children, indices = offspring(key, population, parent_mask, params, variation_fn)
    return place(population, children, ~parent_mask), indices


class _Refill(NamedTuple):
    rounds: jax.Array
    key: jax.Array
    population: object
    vacant: jax.Array
    last_child: object  # a child bred for each slot in the last round it was vacant (placed by "last_child")
    parents: jax.Array  # (pop, 3) the parents of the child each slot holds (or last bred for it)
    evaluations: jax.Array


def refill(
    key: jax.Array,
    population: object,
    objectives: jax.Array,
    parent_mask: jax.Array,
    params: PDEParams,
    variation_fn: VariationFn,
    evaluate: EvaluateFn,
    rounds_per_call: int = 1,
) -> tuple[object, jax.Array, jax.Array, jax.Array, jax.Array]:
    """Abbass's loop (step 2(d)): every slot but the parents' is vacant; a round breeds one child for each slot
    of the population, the children spread over the vacant slots in turn, evaluates them in one call, and fills
    each vacant slot with its first child that dominates that child's main parent. Rounds repeat while a slot is
    vacant, at most `max_rounds`; what a slot vacant at the bound holds follows `on_bound`. Returns (population,
    (pop, 3) parents of each slot's child, vacant, evaluations, rounds).

    rounds_per_call (static): rounds bred and scored in one call (`scored_rounds(evaluate)`), then judged one
    after another. A round's children and scores depend only on its key, never on what earlier rounds placed, so
    the result is that of one round a call wherever the rounds' scores are those of one round a call;
    rounds past the end are scored and thrown away. Why: on a GPU a call's cost is its sequential control steps,
    nearly whatever its batch, so R rounds in one call cost about what one does."""
    num_members = parent_mask.shape[0]
    slots = jnp.arange(num_members)
    paired = jnp.asarray(params.trial_episodes) == TRIAL_EPISODES.index("parents")

    def more(r: _Refill) -> jax.Array:
        return (r.rounds < jnp.asarray(params.max_rounds)) & jnp.any(r.vacant)

    def bred(round_key: jax.Array) -> tuple[jax.Array, object, jax.Array, jax.Array]:
        """One round's evaluation key, children, their (pop, 3) parents, and the episodes each replays."""
        _, k_breed, k_eval = jax.random.split(round_key, 3)
        children, indices = offspring(k_breed, population, parent_mask, params, variation_fn)
        return k_eval, children, indices, jnp.where(paired, indices[:, 0], -1)

    def trial(round_key: jax.Array) -> tuple[object, jax.Array, jax.Array]:
        """One round's children, their (pop, 3) parents and their scores."""
        k_eval, children, indices, episodes_of = bred(round_key)
        return children, indices, evaluate(k_eval, children, episodes_of)

    def judge(r: _Refill, children: object, indices: jax.Array, scores: jax.Array) -> _Refill:
        order = jnp.argsort(~r.vacant, stable=True)  # the vacant slots first, in slot order
        num_vacant = jnp.sum(r.vacant)
        target = order[slots % jnp.maximum(num_vacant, 1)]  # the slot each child is bred for
        accepted = r.vacant[target] & dominates(scores, objectives[indices[:, 0]])
        first = jnp.full(num_members, num_members).at[target].min(jnp.where(accepted, slots, num_members))
        filled = first < num_members
        source = jnp.where(filled, first, jnp.argsort(order))  # the child placed, else the one bred for the slot
        new_population = place(r.population, children, filled, source)
        last_child = place(r.last_child, children, r.vacant & ~filled, source)
        parents = jnp.where(r.vacant[:, None], indices[source], r.parents)
        spent = r.evaluations + jnp.where(num_vacant > 0, num_members, 0)
        key = jax.random.split(r.key, 3)[0]
        return _Refill(r.rounds + 1, key, new_population, r.vacant & ~filled, last_child, parents, spent)

    def one_round(r: _Refill) -> _Refill:
        return judge(r, *trial(r.key))

    def rounds_together(r: _Refill) -> _Refill:
        round_keys = jax.lax.scan(lambda k, _: (jax.random.split(k, 3)[0], k), r.key, length=rounds_per_call)[1]
        k_eval, children, indices, episodes_of = jax.vmap(bred)(round_keys)
        trials = children, indices, scored_rounds(evaluate)(k_eval, children, episodes_of)

        def judged_in_turn(r: _Refill, one: tuple) -> tuple[_Refill, None]:
            return jax.lax.cond(more(r), lambda: judge(r, *one), lambda: r), None

        return jax.lax.scan(judged_in_turn, r, trials)[0]

    unset = jnp.full((num_members, MIN_PARENTS), -1, jnp.int32)
    start = _Refill(jnp.int32(0), key, population, ~parent_mask, population, unset, jnp.int32(0))
    end = jax.lax.while_loop(more, one_round if rounds_per_call == 1 else rounds_together, start)
    placed_anyway = end.vacant & (jnp.asarray(params.on_bound) == ON_BOUND.index("last_child"))
    final = place(end.population, end.last_child, placed_anyway)
    return final, end.parents, end.vacant & ~placed_anyway, end.evaluations, end.rounds


def scored_rounds(evaluate: EvaluateFn) -> Callable[[jax.Array, object, jax.Array], jax.Array]:
    """How `refill` scores R rounds in one call: (keys (R,), candidates and episodes_of with a leading (R,) axis)
    -> (R, pop, m). `evaluate.rounds` where it has one, else `jax.vmap(evaluate)`. Why both: vmap leaves what
    `evaluate` closes over (a robot's worlds and settings) unbatched, and XLA may then lay out and sum a batch
    differently, so that a score differs from one round a call in its last bit, enough to change a run
    (benchmarks/NOTES.md); an evaluator that puts the rounds in its batch as it does members scores each as
    one round a call does."""
    return getattr(evaluate, "rounds", None) or jax.vmap(evaluate)
