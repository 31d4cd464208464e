"""NSGA-II (Deb, Pratap, Agarwal & Meyarivan, IEEE TEVC 6(2), 2002) as an `Algorithm`, after pymoo 0.6's NSGA2.

The Pareto method a reader compares PDE-EMO with first: the same two objectives (Chin & Teo 2008, Section III),
the same genome, population and evaluations a generation (P), another way of selecting and varying. Pure
functions of fixed shapes, written for one run and vmapped over repeats by the caller, as every `Algorithm`.

One generation, as pymoo's `NSGA2` with its defaults runs it (pymoo 0.6: algorithms/moo/nsga2.py and the
operators it names), on a genome of real genes (a `MaskedNetwork`'s weights and biases, or a plain vector) and
binary genes (the hidden-unit bits; none for a plain vector), each kind with pymoo's operators for it
(core/mixed.py's `MixedVariableMating`: SBX and PM for reals, UX and BFM for bits):
1. survival (RankAndCrowding): the P survivors of the last generation and the P offspring just evaluated are
   sorted into non-dominated layers; whole layers survive while they fit, the layer that does not fit by
   descending crowding distance (ties at random). Rank and crowding are those of the 2P merged members;
2. mating selection: binary tournaments over random permutations of the survivors. A winner by Pareto
   dominance, else the larger crowding distance, else a coin (pymoo's `comp_by_dom_and_crowding`);
   `tournament = 1` compares ranks instead of dominance (Deb 2002's crowded-comparison operator);
3. variation, two children per pair of parents. Reals: SBX (Deb & Agrawal 1995; pymoo's: with probability
   crossover_prob a mating is crossed, then each variable with probability crossover_var_prob, spread index
   crossover_eta, children exchanged per variable with probability 0.5, clipped to [low, high]), then
   polynomial mutation (each child with probability mutation_prob, each variable with probability
   min(0.5, real_mutations / number of reals), index mutation_eta). Bits: uniform crossover (a mating crossed
   with probability crossover_prob, then each bit swapped with probability 0.5), then bit-flip mutation (each
   bit with probability min(0.5, bit_mutations / number of bits)). Then, not in pymoo, the min_hidden repair of
   PDE's operator (`pde.genome.switch_on_to_min`), so that both optimisers search the same space;
4. duplicate elimination (pymoo's default `eliminate_duplicates=True`): a child equal in every gene to a
   survivor or to an earlier child is dropped and mating is repeated. Here two rounds of P children are always
   made (fixed shapes) and the first P that are new are kept; if fewer than P are new (pymoo would try again,
   up to 100 times, and then return fewer), the slots left take the first of the dropped ones.

The first generation's survival (pymoo's `advance_after_initial_infill`) sees the initial population only: the
state starts with placeholders of NaN objectives, which `pde.pareto` ranks below every valid member.

Choices for the robot genome, where pymoo has no default: the real genes live in [low, high] = [-10, 10] (SBX
and PM need bounds; the initial N(0, 1) weights of the paper's step 2.0 are clipped into them, which moves
hardly any; with sensor inputs of order 1 a weight of 10 already saturates a logistic unit, 1 / (1 + e^-10) =
0.99995). Objectives come the `pde` way, (P, m) TO MINIMISE; NaN rows (diverged simulations) are dominated by
every valid one. Survivors keep the objectives they were evaluated with (NSGA-II evaluates each member once).

`survivors(state)` is the run's current population with its objectives (the offspring handed out by `step`
are only candidates); `final_survivors` applies the survival to the last evaluated offspring too.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp

from pde.baselines.nsga2_variation import mate, mating_shapes, slices
from pde.genome import MaskedNetwork
from pde.pareto import domination_matrix, nondominated_ranks, valid_rows

TOURNAMENTS = ("dominance", "rank")  # `NSGA2Params.tournament` codes: pymoo's default, Deb 2002's
ROUNDS = 2  # rounds of P children made each generation, for the duplicate elimination


class NSGA2Params(NamedTuple):
    """pymoo 0.6's NSGA2 defaults, traced (a vmappable pytree).

    low, high: bounds of every real gene (pymoo's xl, xu). crossover_prob: probability that a mating is crossed
    (SBX and UX, 0.9). crossover_eta: SBX's distribution index (15). crossover_var_prob: SBX's per-variable
    probability (0.5). mutation_prob: probability that polynomial mutation touches a child (0.9). mutation_eta:
    its distribution index (20). real_mutations, bit_mutations: expected mutated genes of each kind per child,
    the per-gene probability being min(0.5, count / genes of that kind): 1.0 is pymoo's default 1 / n_var.
    tournament: index into TOURNAMENTS. eliminate_duplicates: pymoo's default True. min_hidden: network children
    with fewer hidden units on are repaired, as PDE's (0 disables; ignored without bits).
    """

    low: float = -10.0
    high: float = 10.0
    crossover_prob: float = 0.9
    crossover_eta: float = 15.0
    crossover_var_prob: float = 0.5
    mutation_prob: float = 0.9
    mutation_eta: float = 20.0
    real_mutations: float = 1.0
    bit_mutations: float = 1.0
    tournament: int = 0
    eliminate_duplicates: bool = True
    min_hidden: int = 1


class NSGA2State(NamedTuple):
    """The survivors (P members, the genome's pytree), their (P, m) objectives, their rank (non-dominated layer)
    and crowding distance from the survival that kept them, and the generations done, () int32."""

    survivors: object
    objectives: jax.Array
    rank: jax.Array
    crowding: jax.Array
    generation: jax.Array


class NSGA2Info(NamedTuple):
    """num_parents: () int32, the survivors (all of them enter the tournaments: P). front_size: () int32
    survivors of rank 0. num_duplicates: () int32 children of the first round dropped as duplicates.
    num_refilled: () int32 slots that had to take a duplicate (fewer than P new children in both rounds)."""

    num_parents: jax.Array
    front_size: jax.Array
    num_duplicates: jax.Array
    num_refilled: jax.Array


# --- genes: a population as (P, reals) floats and (P, bits) bools, and back ---------------------------------


def genes(population: object) -> tuple[jax.Array, jax.Array]:
    """(reals (P, R), bits (P, B)) of a `MaskedNetwork` population (weights and biases; hidden bits) or of a
    (P, d) real population (no bits)."""
    if isinstance(population, MaskedNetwork):
        num = population.hidden_mask.shape[0]
        parts = (population.w_in, population.w_out, population.b_hidden, population.b_out)
        return jnp.concatenate([p.reshape(num, -1) for p in parts], axis=1), population.hidden_mask
    return population, jnp.zeros((population.shape[0], 0), bool)


def from_genes(template: object, reals: jax.Array, bits: jax.Array) -> object:
    """The population of `template`'s kind and gene shapes (any leading size) from `genes`' arrays."""
    if not isinstance(template, MaskedNetwork):
        return reals.astype(template.dtype)
    num = reals.shape[0]
    shapes = [p.shape[1:] for p in (template.w_in, template.w_out, template.b_hidden, template.b_out)]
    sizes = [math.prod(s) for s in shapes]
    cuts = [sum(sizes[:i]) for i in range(len(sizes) + 1)]
    parts = [reals[:, a:b].reshape(num, *s) for a, b, s in zip(cuts[:-1], cuts[1:], shapes)]
    dtype = template.w_in.dtype
    w_in, w_out, b_hidden, b_out = (p.astype(dtype) for p in parts)
    return MaskedNetwork(w_in=w_in, w_out=w_out, hidden_mask=bits, b_hidden=b_hidden, b_out=b_out)


def _take(population: object, indices: jax.Array) -> object:
    return jax.tree.map(lambda leaf: leaf[indices], population)


def _concat(a: object, b: object) -> object:
    return jax.tree.map(lambda x, y: jnp.concatenate([x, y.astype(x.dtype)]), a, b)


# --- survival -------------------------------------------------------------------------------------------------


def crowding_distances(objectives: jax.Array, ranks: jax.Array) -> jax.Array:
    """(n, m), (n,) -> (n,) crowding distance of each row within its layer, as pymoo's `calc_crowding_distance`:
    per objective, the gap between a row's two neighbours in the layer (sorted by that objective, ties by index)
    over the layer's range of it, summed and divided by m; the ends of a layer get inf; an objective constant
    over the layer adds 0 (ends included); a layer of one or two rows is inf. Invalid rows get 0."""
    n, m = objectives.shape
    valid = valid_rows(objectives)
    values = jnp.where(valid[:, None], objectives, 0.0)
    index = jnp.arange(n)
    layer_size = jax.ops.segment_sum(jnp.ones((n,), jnp.int32), ranks, num_segments=n + 1)[ranks]

    def one_objective(v: jax.Array) -> jax.Array:
        order = jnp.lexsort((index, v, ranks))
        sv, sr = v[order], ranks[order]
        same_before = jnp.concatenate([jnp.zeros((1,), bool), sr[1:] == sr[:-1]])
        same_after = jnp.concatenate([sr[:-1] == sr[1:], jnp.zeros((1,), bool)])
        before = jnp.where(same_before, jnp.roll(sv, 1), -jnp.inf)
        after = jnp.where(same_after, jnp.roll(sv, -1), jnp.inf)
        span = (jax.ops.segment_max(v, ranks, num_segments=n + 1) - jax.ops.segment_min(v, ranks, num_segments=n + 1))[
            sr
        ]
        gap = jnp.where(span > 0, (sv - before) / jnp.where(span > 0, span, 1.0), 0.0)
        gap = gap + jnp.where(span > 0, (after - sv) / jnp.where(span > 0, span, 1.0), 0.0)
        return jnp.zeros((n,), v.dtype).at[order].set(gap)

    distance = jnp.sum(jax.vmap(one_objective, in_axes=1, out_axes=1)(values), axis=1) / m
    distance = jnp.where(layer_size <= 2, jnp.inf, distance)
    return jnp.where(valid, distance, 0.0)


def survive(
    tiebreak: jax.Array | None, objectives: jax.Array, num_survivors: int
) -> tuple[jax.Array, jax.Array, jax.Array]:
    """pymoo's RankAndCrowding survival: (n, m) -> (indices (num_survivors,) of the survivors, ranks (n,),
    crowding (n,)). By rank, then descending crowding, then the lower `tiebreak` ((n,) U[0, 1), a random order;
    None: the lower index)."""
    ranks = nondominated_ranks(objectives)
    crowding = crowding_distances(objectives, ranks)
    tiebreak = jnp.arange(objectives.shape[0]) if tiebreak is None else tiebreak
    order = jnp.lexsort((tiebreak, -crowding, ranks))
    return order[:num_survivors], ranks, crowding


# --- mating selection -----------------------------------------------------------------------------------------


def tournament_winners(
    u_perm: jax.Array, u_coin: jax.Array, objectives: jax.Array, rank: jax.Array, crowding: jax.Array, tournament
) -> jax.Array:
    """(W,) indices of the winners of W binary tournaments between members drawn as pymoo draws them (consecutive
    pairs of concatenated random permutations, each the argsort of a row of `u_perm`, (ceil(2W / P), P) U[0, 1)),
    won by dominance (or rank), then by the larger crowding distance, then by a coin (`u_coin`, (W,) U[0, 1))."""
    num_winners = u_coin.shape[0]
    a, b = jnp.argsort(u_perm, axis=1).reshape(-1)[: 2 * num_winners].reshape(num_winners, 2).T
    dominates = domination_matrix(objectives)
    by_dominance = jnp.where(dominates[a, b], 1, jnp.where(dominates[b, a], -1, 0))
    by_rank = jnp.sign(rank[b] - rank[a])
    first = jnp.where(jnp.asarray(tournament) == TOURNAMENTS.index("rank"), by_rank, by_dominance)
    coin = jnp.where(u_coin < 0.5, 1, -1)
    by_crowding = jnp.where(crowding[a] > crowding[b], 1, jnp.where(crowding[a] < crowding[b], -1, coin))
    return jnp.where(jnp.where(first != 0, first, by_crowding) > 0, a, b)


def _round_shapes(num_members: int, num_children: int, num_reals: int, num_bits: int) -> list[tuple[int, ...]]:
    """The uniforms one round of `num_children` children uses: tournament permutations and coins, matings'."""
    num_matings = math.ceil(num_children / 2)
    per_mating = sum(math.prod(shape) for shape in mating_shapes(num_reals, num_bits))
    perm_shape = (math.ceil(4 * num_matings / num_members), num_members)
    return [perm_shape, (2 * num_matings,), (num_matings, per_mating)]


def offspring(
    uniforms: jax.Array, state: NSGA2State, num_children: int, params: NSGA2Params
) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
    """ROUNDS rounds of tournaments and matings from the survivors; the first `num_children` children that are
    new (pymoo's duplicate elimination). uniforms: (ROUNDS, size) U[0, 1), the sizes `_round_shapes` lists.
    Returns (reals, bits, children dropped, slots refilled with a drop)."""
    reals, bits = genes(state.survivors)
    num_matings = math.ceil(num_children / 2)
    num_winners = 2 * num_matings
    shapes = _round_shapes(reals.shape[0], num_children, reals.shape[1], bits.shape[1])

    def round_(flat: jax.Array) -> tuple[jax.Array, jax.Array]:
        u_perm, u_coin, u_mating = slices(flat, shapes)
        winners = tournament_winners(u_perm, u_coin, state.objectives, state.rank, state.crowding, params.tournament)
        winners = winners.reshape(num_matings, 2)
        pair = (reals[winners[:, 0]], reals[winners[:, 1]], bits[winners[:, 0]], bits[winners[:, 1]])
        child_reals, child_bits = jax.vmap(mate, (0, 0, 0, 0, 0, None))(u_mating, *pair, params)
        # pymoo's order: every mating's first child, then every second child; a last odd one is cut off.
        flat_children = lambda x: jnp.swapaxes(x, 0, 1).reshape(num_winners, -1)[:num_children]  # noqa: E731
        return flat_children(child_reals), flat_children(child_bits)

    child_reals, child_bits = jax.vmap(round_)(uniforms)
    child_reals = child_reals.reshape(ROUNDS * num_children, -1)
    child_bits = child_bits.reshape(ROUNDS * num_children, -1)
    new = ~duplicates(child_reals, child_bits, reals, bits) | ~jnp.asarray(params.eliminate_duplicates)
    order = jnp.lexsort((jnp.arange(new.shape[0]), ~new))[:num_children]  # new ones first, each in its order
    dropped = jnp.sum(~new[:num_children]).astype(jnp.int32)  # of the first round, which pymoo makes first
    refilled = jnp.maximum(num_children - jnp.sum(new), 0).astype(jnp.int32)
    return child_reals[order], child_bits[order], dropped, refilled


def duplicates(reals: jax.Array, bits: jax.Array, kept_reals: jax.Array, kept_bits: jax.Array) -> jax.Array:
    """(C,) bool: True for a child equal in every gene to a kept member or to an earlier child (pymoo's
    DefaultDuplicateElimination, which keeps the first of equal children)."""
    children = jnp.concatenate([reals, bits.astype(reals.dtype)], axis=1)
    kept = jnp.concatenate([kept_reals, kept_bits.astype(kept_reals.dtype)], axis=1)
    of_kept = jnp.any(jnp.all(children[:, None, :] == kept[None, :, :], axis=-1), axis=1)
    same = jnp.all(children[:, None, :] == children[None, :, :], axis=-1)
    earlier = jnp.tril(jnp.ones(same.shape, bool), k=-1)  # [i, j] True iff j < i
    return of_kept | jnp.any(same & earlier, axis=1)


# --- the Algorithm --------------------------------------------------------------------------------------------


def init(key: jax.Array, population: object, params: NSGA2Params, num_objectives: int = 2) -> tuple[NSGA2State, object]:
    """The initial population (e.g. the paper's step 2.0 draw), real genes clipped into [low, high], is evaluated
    as given; the state holds it with NaN objectives, placeholders that the first survival ranks last."""
    del key
    reals, bits = genes(population)
    population = from_genes(population, jnp.clip(reals, params.low, params.high), bits)
    num = reals.shape[0]
    nan = jnp.full((num, num_objectives), jnp.nan, reals.dtype)
    state = NSGA2State(population, nan, jnp.zeros((num,), jnp.int32), jnp.zeros((num,), reals.dtype), jnp.int32(0))
    return state, population


def step(
    key: jax.Array, state: NSGA2State, population: object, objectives: jax.Array, params: NSGA2Params
) -> tuple[NSGA2State, object, NSGA2Info]:
    """One generation: `population` (the P offspring handed out last, P members) was evaluated to `objectives`
    (P, m) TO MINIMISE. Survival of the P + P, then P new offspring to evaluate."""
    num = objectives.shape[0]
    if num < 2:
        raise ValueError(f"NSGA-II needs a population of at least 2, got {num}")
    # All the step's randomness is one uniform draw: each `jax.random` call costs compile time (see pde.sampling).
    reals, bits = genes(population)
    round_size = sum(math.prod(shape) for shape in _round_shapes(num, num, reals.shape[1], bits.shape[1]))
    uniforms = jax.random.uniform(key, (2 * num + ROUNDS * round_size,))
    state = _survival(uniforms[: 2 * num], state, population, objectives)
    reals, bits, dropped, refilled = offspring(uniforms[2 * num :].reshape(ROUNDS, round_size), state, num, params)
    info = NSGA2Info(
        num_parents=jnp.int32(num),
        front_size=jnp.sum(state.rank == 0).astype(jnp.int32),
        num_duplicates=dropped,
        num_refilled=refilled,
    )
    return state, from_genes(population, reals, bits), info


def _survival(tiebreak: jax.Array | None, state: NSGA2State, population: object, objectives: jax.Array) -> NSGA2State:
    """The survivors of the state's members and the evaluated `population`, merged in that order (pymoo's)."""
    members = _concat(state.survivors, population)
    merged = jnp.concatenate([state.objectives, objectives.astype(state.objectives.dtype)])
    chosen, ranks, crowding = survive(tiebreak, merged, objectives.shape[0])
    return NSGA2State(
        _take(members, chosen),
        merged[chosen],
        ranks[chosen],
        crowding[chosen].astype(state.crowding.dtype),
        state.generation + 1,
    )


def survivors(state: NSGA2State) -> tuple[object, jax.Array]:
    """The run's population, P members, and their (P, m) objectives: the survivors of the last step."""
    return state.survivors, state.objectives


def population_of(state: NSGA2State, evaluated: object, objectives: jax.Array) -> tuple[object, jax.Array]:
    """The run's population (`pde.algorithm.Algorithm.population_of`): the survivors, not the offspring evaluated."""
    del evaluated, objectives
    return survivors(state)


def final_survivors(
    state: NSGA2State, population: object, objectives: jax.Array, key: jax.Array | None = None
) -> tuple[object, jax.Array]:
    """The population once the last evaluated offspring have met the survival (what pymoo returns after its
    last generation): P members and their objectives. Ties at the cut go to the lower index without a key."""
    tiebreak = None if key is None else jax.random.uniform(key, (2 * objectives.shape[0],))
    final = _survival(tiebreak, state, population, objectives)
    return final.survivors, final.objectives
