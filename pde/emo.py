"""One generation of the elitist PDE-EMO as a pure, jittable step.

Chin & Teo (2008), Section III, steps 3.1-4.2, after Abbass, Sarker & Newton (CEC 2001):
label the non-dominated members as parents, adding the next layers while there are fewer than three
("non-dominated" in the sense `PDEParams.parent_selection` names: Pareto dominance, or the paper's step-3.2
definition, optimal in at least one objective);
delete only the others (elitism); refill every deleted slot with a child of a random main parent and two
supporting parents, all three distinct members of the parent set.

Objectives are TO MINIMISE, shape (pop, m): negate what is maximised (the robot side passes
(-fitness, hidden units)). Cases the paper leaves open, decided here:
- NaN objectives are worst (see `pde.pareto`): such members are dominated by every valid member.
- Ties: equal objective vectors do not dominate each other, so duplicates are all non-dominated.
- Every member non-dominated (ties, or late in a run on ZDT): the parent set is capped at
  max(min_parents, floor(max_parent_fraction * pop)) (defaults 3 and half the population) and, beyond the cap,
  the most crowded parent is pruned one at a time, as Abbass (2001) does: the one whose average distance (in objective
  space, each objective scaled by its range over the labelled set) to its two nearest fellow parents is least.
  Members of added layers (rank > 0) are pruned before any of the first front, so the first front is kept
  whole whenever it fits under the cap, and within a layer exact duplicates go first, which leaves the
  front's set of objective vectors unchanged while it has no more distinct vectors than the cap.
  max_parent_fraction = 1.0 is the paper read literally: no cap, and no child at all when every member is
  non-dominated.
- Zero hidden units: not the step's business (it never looks inside a genome). The masked-network operator's
  min_hidden repair (default 1) keeps every child at one unit or more, and `init_population(min_hidden=1)`
  can do the same for step 2.0. A zero-unit network that does enter the population has the least possible
  complexity, so it stays non-dominated (an elite) until a zero-unit network with a better behaviour appears.

When a child is placed (`PDEParams.acceptance`; Section III: the trial vector replaces the base vector "only if it
is better [25]"): every child (the default), Abbass's rule within the generation ("dominates", which needs an
`evaluate` function), or judged at the next generation ("dominates_next"). Readings made here:
- "Better" is Pareto dominance over both objectives, as Abbass's step 2(d)iv says ("if the child dominates the main
  parent"); the main parent's objectives are those of this generation's step 3.1. A member with a NaN objective
  dominates nothing, so a diverged child is never placed.
- "dominates" breeds, each round, as many children as the population holds, spread over the vacant slots in turn
  (slot order), every child from its own three random parents: a slot takes the first of its children that is
  accepted. Children are independent trials from the same parent set, so the accepted ones are distributed as in
  Abbass's one-child-at-a-time loop, in fewer rounds; the evaluations spent are counted (`StepInfo.evaluations`).
- A vacant slot (`Placement.vacant`) holds no member: its objectives are read as NaN, so it is never a parent
  and never tested, and the next generation breeds it again.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from pde.breeding import MIN_PARENTS, EvaluateFn, breed, refill
from pde.genome import MaskedNetwork
from pde.params import ACCEPTANCES, PARENT_SELECTIONS, PDEParams
from pde.pareto import dominates, extreme_layers, nondominated_ranks
from pde.variation import VariationFn, masked_network_variation, real_vector_variation


class Placement(NamedTuple):
    """Which slots of a population hold members (`PDEParams.acceptance`), carried from one step to the next.

    vacant: (pop,) bool, True for a slot with no member (its child was not accepted).
    main_parent: (pop,) int32, for "dominates_next", the slot of the main parent of a child still to be judged
        (the parent keeps its slot); -1 elsewhere.
    """

    vacant: jax.Array
    main_parent: jax.Array


def full_placement(num_members: int) -> Placement:
    """Every slot a member, none to judge: a new population's placement."""
    return Placement(jnp.zeros((num_members,), bool), jnp.full((num_members,), -1, jnp.int32))


class StepInfo(NamedTuple):
    """What one step decided, per slot of the population.

    parent_mask: (pop,) bool, True for the members kept untouched (the parents, i.e. the elite).
    ranks: (pop,) int32 layer of the incoming objectives under the parent selection in use (0 = first front):
        the non-dominated layer ("pareto"), or the `pde.pareto.extreme_layers` layer ("extremes").
    parent_indices: (pop, 3) int32 slots of (alpha1, alpha2, alpha3) of the child in each slot; -1 where
        the slot kept its elite.
    num_parents: () int32, the size of the parent set.
    num_pruned: () int32, labelled members removed by the cap on the parent set.
    placement: the new population's `Placement`.
    members: (pop,) bool, the slots of the incoming population that held members once judged (False: vacant).
    evaluations: () int32, children evaluated within the step ("dominates"' refill rounds; 0 otherwise).
    rounds: () int32, refill rounds run.
    """

    parent_mask: jax.Array
    ranks: jax.Array
    parent_indices: jax.Array
    num_parents: jax.Array
    num_pruned: jax.Array
    placement: Placement
    members: jax.Array
    evaluations: jax.Array
    rounds: jax.Array


def judged(objectives: jax.Array, placement: Placement, params: PDEParams) -> jax.Array:
    """(pop,) bool: the slots that hold members once "dominates_next" has judged the children placed last step
    (each against its main parent, both scored in this evaluation)."""
    on_trial = (placement.main_parent >= 0) & (jnp.asarray(params.acceptance) == ACCEPTANCES.index("dominates_next"))
    parent = objectives[jnp.maximum(placement.main_parent, 0)]
    return ~placement.vacant & ~(on_trial & ~dominates(objectives, parent))


def members_only(objectives: jax.Array, members: jax.Array) -> jax.Array:
    """Objectives with every vacant slot's row NaN (worst: never a parent, never on a front)."""
    return jnp.where(members[..., None], objectives, jnp.nan)


def parent_cap(num_members: int, params: PDEParams) -> jax.Array:
    """max(min_parents, floor(max_parent_fraction * num_members)), never above num_members."""
    cap = jnp.floor(jnp.asarray(params.max_parent_fraction) * num_members).astype(jnp.int32)
    return jnp.clip(cap, jnp.asarray(params.min_parents, jnp.int32), num_members)


def label_parents(ranks: jax.Array, min_parents: jax.Array | int = MIN_PARENTS) -> jax.Array:
    """(pop,) ranks -> (pop,) bool: the first front, plus whole next layers until at least `min_parents` (3.2:
    three)."""
    floor_rank = jnp.sort(ranks)[jnp.asarray(min_parents, jnp.int32) - 1]
    return ranks <= floor_rank


def _scaled(objectives: jax.Array, where: jax.Array) -> jax.Array:
    """Objectives scaled to [0, 1] by their range over `where`; non-finite entries become 0."""
    finite = jnp.isfinite(objectives) & where[:, None]
    low = jnp.min(jnp.where(finite, objectives, jnp.inf), axis=0)
    high = jnp.max(jnp.where(finite, objectives, -jnp.inf), axis=0)
    span = jnp.where(high > low, high - low, 1.0)
    scaled = (objectives - low) / span
    return jnp.where(jnp.isfinite(scaled), scaled, 0.0)


def neighbourhood_distance(points: jax.Array, where: jax.Array) -> jax.Array:
    """(n, m), (n,) -> (n,): mean distance of each point to its two nearest others within `where`."""
    n = points.shape[0]
    distance = jnp.sqrt(jnp.sum((points[:, None, :] - points[None, :, :]) ** 2, axis=-1))
    others = where[None, :] & ~jnp.eye(n, dtype=bool)
    distance = jnp.where(others, distance, jnp.inf)
    nearest_two = -jax.lax.top_k(-distance, 2)[0]
    return jnp.mean(nearest_two, axis=-1)


def prune_crowded(objectives: jax.Array, parent_mask: jax.Array, ranks: jax.Array, cap: jax.Array) -> jax.Array:
    """Remove parents one at a time until at most `cap` remain (Abbass 2001's neighbourhood rule).

    The worst layer present goes first; within it, a member whose objective vector another remaining parent
    shares, else the parent with the least neighbourhood distance (ties: the lowest slot).
    """
    points = _scaled(objectives, parent_mask)
    n = objectives.shape[0]
    same = jnp.all(objectives[:, None, :] == objectives[None, :, :], axis=-1) & ~jnp.eye(n, dtype=bool)

    def cond(mask: jax.Array) -> jax.Array:
        return jnp.sum(mask) > cap

    def body(mask: jax.Array) -> jax.Array:
        worst_layer = mask & (ranks == jnp.max(jnp.where(mask, ranks, -1)))
        duplicated = jnp.any(same & mask[None, :], axis=1)
        crowding = jnp.where(duplicated, -1.0, neighbourhood_distance(points, mask))
        return mask.at[jnp.argmin(jnp.where(worst_layer, crowding, jnp.inf))].set(False)

    return jax.lax.while_loop(cond, body, parent_mask)


def selection_layers(objectives: jax.Array, parent_selection: jax.Array | int) -> jax.Array:
    """(pop, m) -> (pop,) int32 layers by the definition `PDEParams.parent_selection` names (traced: both are
    computed and one is kept, so the default's layers are exactly `nondominated_ranks`)."""
    extremes = jnp.asarray(parent_selection) == PARENT_SELECTIONS.index("extremes")
    return jnp.where(extremes, extreme_layers(objectives), nondominated_ranks(objectives))


def select_parents(objectives: jax.Array, params: PDEParams) -> tuple[jax.Array, jax.Array, jax.Array]:
    """Steps 3.1-4.0: (pop, m) objectives -> (parent_mask, ranks, num_pruned)."""
    ranks = selection_layers(objectives, params.parent_selection)
    labelled = label_parents(ranks, params.min_parents)
    parent_mask = prune_crowded(objectives, labelled, ranks, parent_cap(ranks.shape[0], params))
    return parent_mask, ranks, jnp.sum(labelled) - jnp.sum(parent_mask)


def default_variation(population: object, bounds: tuple[float, float] | None = None) -> VariationFn:
    """The paper's operator for a `MaskedNetwork` population; for real vectors the DE operator clipped to `bounds`
    (low, high), which they need: DE's difference steps, unbounded, run a box-bounded problem off to +-inf."""
    if isinstance(population, MaskedNetwork):
        return masked_network_variation()
    if bounds is None:
        raise ValueError("a real-vector population needs bounds=(low, high) (e.g. the problem's) or a variation_fn")
    return real_vector_variation(low=bounds[0], high=bounds[1])


def _check_shapes(population: object, objectives: jax.Array) -> None:
    """Static checks: a (pop, m) objectives array, pop >= 3, every leaf with leading axis pop."""
    if objectives.ndim != 2:
        raise ValueError(f"objectives must be (pop, m), got shape {objectives.shape}")
    num_members = objectives.shape[0]
    if num_members < MIN_PARENTS:
        raise ValueError(f"PDE needs a population of at least {MIN_PARENTS}, got {num_members}")
    for leaf in jax.tree.leaves(population):
        if leaf.shape[:1] != (num_members,):
            raise ValueError(f"every population leaf needs leading axis {num_members}, got shape {leaf.shape}")


def step(
    key: jax.Array,
    population: object,
    objectives: jax.Array,
    params: PDEParams | None = None,
    variation_fn: VariationFn | None = None,
    bounds: tuple[float, float] | None = None,
    evaluate: EvaluateFn | None = None,
    placement: Placement | None = None,
    rounds_per_call: int = 1,
) -> tuple[object, StepInfo]:
    """One generation: keep the parents in their slots, fill every other slot with a child.

    population: any pytree whose leaves have leading axis pop (a `MaskedNetwork` or a (pop, d) array).
    objectives: (pop, m) of that population, TO MINIMISE. variation_fn(key, params, main, support_1, support_2)
    makes one child (default: `default_variation(population, bounds)`). evaluate (`EvaluateFn`) scores the refill
    rounds of acceptance "dominates" (None: that rule cannot run, and is not traced).
    placement: which slots hold members (the last step's `StepInfo.placement`; default: all). rounds_per_call
    (static): refill rounds scored in one call of `evaluate` (`pde.breeding.refill`). Returns
    the new population (same shapes) and `StepInfo`.
    """
    _check_shapes(population, objectives)
    params = PDEParams() if params is None else params
    variation_fn = default_variation(population, bounds) if variation_fn is None else variation_fn
    num_members = objectives.shape[0]
    placement = full_placement(num_members) if placement is None else placement
    members = judged(objectives, placement, params)
    objectives = members_only(objectives, members)
    parent_mask, ranks, num_pruned = select_parents(objectives, params)

    new_population, indices = breed(key, population, parent_mask, params, variation_fn)
    vacant, evaluations, rounds = jnp.zeros((num_members,), bool), jnp.int32(0), jnp.int32(0)
    acceptance = jnp.asarray(params.acceptance)
    if evaluate is not None:
        refilled = refill(
            jax.random.fold_in(key, 1),
            population,
            objectives,
            parent_mask,
            params,
            variation_fn,
            evaluate,
            rounds_per_call,
        )
        use = acceptance == ACCEPTANCES.index("dominates")
        ours = (new_population, indices, vacant, evaluations, rounds)
        new_population, indices, vacant, evaluations, rounds = jax.tree.map(
            lambda a, b: jnp.where(use, a, b), refilled, ours
        )
    elif not isinstance(acceptance, jax.core.Tracer) and int(acceptance) == ACCEPTANCES.index("dominates"):
        raise ValueError('acceptance "dominates" evaluates children within the step: pass evaluate=')
    on_trial = (acceptance == ACCEPTANCES.index("dominates_next")) & ~parent_mask
    info = StepInfo(
        parent_mask=parent_mask,
        ranks=ranks,
        parent_indices=jnp.where(parent_mask[:, None], -1, indices),
        num_parents=jnp.sum(parent_mask).astype(jnp.int32),
        num_pruned=num_pruned.astype(jnp.int32),
        placement=Placement(vacant, jnp.where(on_trial, indices[:, 0], -1).astype(jnp.int32)),
        members=members,
        evaluations=evaluations,
        rounds=rounds,
    )
    return new_population, info
