"""pde.baselines.nsga2: its parts against pymoo 0.6's (crowding distance, survival, SBX and polynomial mutation
drawn side by side), its tournaments on hand-made populations, a step's invariants (bounds, elitism, no
duplicates, NaN worst, jit/vmap/key equivalences) on real vectors and networks, and, slow, its ZDT1
hypervolume beside pymoo's NSGA2 at equal evaluations."""

from __future__ import annotations

import importlib.util
import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from pde.baselines import NSGA2, nsga2, nsga2_variation
from pde.benchmarks import main as benchmark
from pde.genome import init_population
from pde.pareto import nondominated_ranks

needs_pymoo = pytest.mark.skipif(importlib.util.find_spec("pymoo") is None, reason="no pymoo (the pymoo extra)")
POP, DIM = 12, 6
BOX = nsga2.NSGA2Params(low=0.0, high=1.0, min_hidden=0)


def traced(params: nsga2.NSGA2Params) -> nsga2.NSGA2Params:
    return nsga2.NSGA2Params(*(jnp.asarray(v) for v in params))


def toy_objectives(x: jax.Array) -> jax.Array:
    """(P, d) -> (P, 2): two competing quadratics (a convex front between the corners 0 and 1)."""
    return jnp.stack([jnp.sum(x**2, -1), jnp.sum((x - 1.0) ** 2, -1)], axis=-1)


@pytest.fixture(scope="module")
def real_step():
    return jax.jit(NSGA2.step)


@pytest.fixture(scope="module")
def tournaments():
    """tournaments(key, objectives, ranks, crowding, num_winners, code) -> winners, one compile per shape."""
    run = jax.jit(nsga2.tournament_winners)

    def play(key, objectives, ranks, crowding, num_winners, tournament):
        num_perms = -(-2 * num_winners // objectives.shape[0])
        u = jax.random.uniform(key, (num_perms * objectives.shape[0] + num_winners,))
        u_perm, u_coin = u[:-num_winners].reshape(num_perms, -1), u[-num_winners:]
        return run(u_perm, u_coin, objectives, ranks, crowding, jnp.int32(tournament))

    return play


@pytest.fixture(scope="module")
def crowding():
    return jax.jit(lambda f: nsga2.crowding_distances(f, nondominated_ranks(f)))


def test_crowding_distance_of_a_hand_made_layer(crowding) -> None:
    # One layer of three on a line: the ends inf, the middle (2/2 + 2/2) / 2 = 1; a lone dominated point inf.
    objectives = jnp.array([[0.0, 2.0], [1.0, 1.0], [2.0, 0.0], [3.0, 3.0]])
    np.testing.assert_array_equal(np.asarray(crowding(objectives)), [np.inf, 1.0, np.inf, np.inf])


@needs_pymoo
def test_crowding_distance_is_pymoos(crowding) -> None:
    from pymoo.operators.survival.rank_and_crowding.metrics import calc_crowding_distance
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

    rng = np.random.default_rng(0)
    for trial in range(20):  # continuous values, and small integers (ties, duplicates, constant objectives)
        f = rng.integers(0, 4, (30, 2)).astype(float) if trial % 2 else rng.random((30, 2))
        expected = np.zeros(30)
        for front in NonDominatedSorting().do(f):
            expected[front] = np.inf if len(front) <= 2 else calc_crowding_distance(f[front])
        np.testing.assert_allclose(np.asarray(crowding(jnp.asarray(f, jnp.float32))), expected, rtol=1e-5)


@needs_pymoo
def test_survival_keeps_the_members_pymoo_keeps() -> None:
    from pymoo.core.population import Population
    from pymoo.core.problem import Problem
    from pymoo.operators.survival.rank_and_crowding import RankAndCrowding

    rng = np.random.default_rng(1)
    survive = jax.jit(lambda u, f: nsga2.survive(u, f, 20))
    problem = Problem(n_var=1, n_obj=2, xl=0.0, xu=1.0)
    untied = 0
    for trial in range(10):
        f = rng.random((40, 2))
        population = Population.new("F", f, "index", np.arange(40))
        kept = RankAndCrowding().do(problem, population, n_survive=20, random_state=np.random.default_rng(trial))
        chosen, ranks, crowding = survive(jnp.asarray(rng.random(40), jnp.float32), jnp.asarray(f, jnp.float32))
        ours = np.asarray(chosen)
        theirs = kept.get("index").astype(int)
        # The same (rank, crowding) for the survivors; the same members unless a coin settled a tie at the cut
        # (the ends of a layer all have crowding inf).
        key = lambda i: (int(ranks[i]), float(crowding[i]))  # noqa: E731
        assert sorted(map(key, ours)) == sorted(map(key, theirs))
        dropped = np.setdiff1d(np.arange(40), ours)
        if key(ours[-1]) not in set(map(key, dropped)):
            untied += 1
            assert set(ours.tolist()) == set(theirs.tolist())
    assert untied >= 5


@needs_pymoo
def test_sbx_and_polynomial_mutation_draw_pymoos_children() -> None:
    """Many children of one pair of parents, ours and pymoo's: the same distribution (quantiles)."""
    from pymoo.operators.crossover.sbx import cross_sbx
    from pymoo.operators.mutation.pm import mut_pm

    n, x1, x2 = 20000, 0.2, 0.7
    u = jax.random.uniform(jax.random.key(0), (4, n))
    ours_sbx = jax.vmap(lambda a, b, c: nsga2_variation.sbx(jnp.array([x1]), jnp.array([x2]), a, b, c, BOX))(
        u[0, :, None] * 0.0, u[1, :, None], u[2, :, None]
    )[0][:, 0]  # every variable crossed (u_var = 0 < 0.5), so the spread alone is compared
    X = np.stack([np.full((n, 1), x1), np.full((n, 1), x2)])
    ones = np.ones((n, 1))
    theirs_sbx = cross_sbx(
        X, np.zeros(1), np.ones(1), 15.0 * ones, ones, 0.5 * ones, random_state=np.random.default_rng(0)
    )
    quantiles = np.linspace(0.02, 0.98, 25)
    np.testing.assert_allclose(np.quantile(ours_sbx, quantiles), np.quantile(theirs_sbx[0, :, 0], quantiles), atol=0.01)

    x = jnp.full((n, 1), 0.3)
    every = nsga2.NSGA2Params(low=0.0, high=1.0, mutation_prob=1.0, real_mutations=1.0)  # one gene: always mutated
    ours_pm = jax.vmap(lambda xi, a, b: nsga2_variation.polynomial_mutation(xi, 0.0, a, b, every))(
        x, u[3, :, None] * 0.0, u[0, :, None]
    )
    theirs_pm = mut_pm(
        np.full((n, 1), 0.3),
        np.zeros(1),
        np.ones(1),
        np.full(n, 20.0),
        np.ones(n),
        False,
        random_state=np.random.default_rng(1),
    )
    np.testing.assert_allclose(np.quantile(ours_pm, quantiles), np.quantile(theirs_pm, quantiles), atol=0.01)


@pytest.mark.parametrize("tournament", nsga2.TOURNAMENTS)
def test_tournaments_on_a_chain_of_dominance(tournament: str, tournaments) -> None:
    """Member i dominates member j iff i < j: every pair is won by its lower index, so over two permutations
    (10 tournaments of 10 members) the best wins exactly the two it enters, the worst none."""
    objectives = jnp.stack([jnp.arange(10.0), jnp.arange(10.0)], axis=1)
    ranks = nondominated_ranks(objectives)
    crowding = -jnp.arange(10.0)  # larger for the better: no test of crowding here
    wins = tournaments(jax.random.key(3), objectives, ranks, crowding, 10, nsga2.TOURNAMENTS.index(tournament))
    counts = np.bincount(np.asarray(wins), minlength=10)
    assert counts[0] == 2 and counts[9] == 0


def test_crowding_decides_between_non_dominated_members(tournaments) -> None:
    """A front of 10: dominance decides nothing, so the larger crowding distance wins; ties (the two inf ends)
    by a coin, about half each."""
    front = jnp.stack([jnp.arange(10.0), -jnp.arange(10.0)], axis=1)
    crowding = jnp.array([jnp.inf, 1, 2, 3, 4, 5, 6, 7, 8, jnp.inf])
    wins = np.asarray(tournaments(jax.random.key(0), front, jnp.zeros(10, jnp.int32), crowding, 2000, 0))
    counts = np.bincount(wins, minlength=10)
    assert counts[1] == 0  # the least crowded finite member never wins: every rival has more or inf
    assert 0.4 < counts[0] / (counts[0] + counts[9]) < 0.6


def test_a_step_on_real_vectors(real_step) -> None:
    params = traced(BOX)
    population = jax.random.uniform(jax.random.key(0), (POP, DIM))
    state, population = NSGA2.init(jax.random.key(1), population, params)
    objectives = toy_objectives(population)
    state, children, info = real_step(jax.random.key(2), state, population, objectives, params)
    # The first survival sees the initial population only (the placeholders rank last).
    np.testing.assert_array_equal(np.sort(np.asarray(state.survivors), 0), np.sort(np.asarray(population), 0))
    assert children.shape == (POP, DIM) and np.all((np.asarray(children) >= 0) & (np.asarray(children) <= 1))
    assert int(info.num_parents) == POP and int(info.num_refilled) == 0
    kept = np.asarray(state.survivors)
    assert not np.any(np.all(np.asarray(children)[:, None] == kept[None], -1))  # no child copies a survivor
    assert len({c.tobytes() for c in np.asarray(children)}) == POP  # nor another child
    # The next generation: elitist, the best of the 2P merged members survive, with their own objectives.
    child_objectives = toy_objectives(children).at[0].set(jnp.nan)  # one child diverged
    after, _, _ = real_step(jax.random.key(3), state, children, child_objectives, params)
    merged = np.concatenate([np.asarray(state.objectives), np.asarray(child_objectives)])
    ranks = np.asarray(nondominated_ranks(jnp.asarray(merged)))
    kept_ranks = np.sort([ranks[np.flatnonzero((merged == row).all(1))[0]] for row in np.asarray(after.objectives)])
    np.testing.assert_array_equal(kept_ranks, np.sort(ranks)[:POP])  # the P best layers
    assert np.all(np.isfinite(np.asarray(after.objectives)))  # the NaN child lost to every valid member


def test_same_key_same_step_and_vmap_equals_a_loop(real_step) -> None:
    params = traced(BOX)
    populations = jax.random.uniform(jax.random.key(4), (3, POP, DIM))
    starts = jax.vmap(NSGA2.init, (0, 0, None))(jax.random.split(jax.random.key(5), 3), populations, params)
    states, first = starts
    keys = jax.random.split(jax.random.key(6), 3)
    batched = jax.jit(jax.vmap(NSGA2.step, (0, 0, 0, 0, None)))(keys, states, first, toy_objectives(first), params)
    for r in range(3):
        one = jax.tree.map(lambda x, r=r: x[r], (states, first))
        alone = real_step(keys[r], one[0], one[1], toy_objectives(one[1]), params)
        again = real_step(keys[r], one[0], one[1], toy_objectives(one[1]), params)
        for a, b, c in zip(jax.tree.leaves(alone), jax.tree.leaves(again), jax.tree.leaves(batched)):
            np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
            np.testing.assert_allclose(np.asarray(a), np.asarray(c[r]), rtol=1e-6, atol=1e-7)


def test_a_step_on_masked_networks_keeps_the_genome_and_its_bounds() -> None:
    params = traced(nsga2.NSGA2Params(low=-2.0, high=2.0, min_hidden=2))
    population = init_population(jax.random.key(0), POP, 4, 5, 2)
    reals, bits = nsga2.genes(population)
    assert reals.shape == (POP, 4 * 5 + 5 * 2 + 5 + 2) and bits.shape == (POP, 5)
    back = nsga2.from_genes(population, reals, bits)
    for a, b in zip(jax.tree.leaves(back), jax.tree.leaves(population)):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    state, population = NSGA2.init(jax.random.key(1), population, params)
    assert float(jnp.max(jnp.abs(population.w_in))) <= 2.0  # the N(0, 1) start clipped into the bounds
    fitness = -jnp.sum(population.w_in[:, 0, :] * population.hidden_mask, -1)
    objectives = jnp.stack([fitness, jnp.sum(population.hidden_mask, -1).astype(jnp.float32)], -1)
    state, children, _ = jax.jit(NSGA2.step)(jax.random.key(2), state, population, objectives, params)
    assert jax.tree.structure(children) == jax.tree.structure(population)
    assert all(
        a.shape == b.shape and a.dtype == b.dtype
        for a, b in zip(jax.tree.leaves(children), jax.tree.leaves(population))
    )
    assert np.all(np.abs(np.asarray(nsga2.genes(children)[0])) <= 2.0)
    assert np.all(np.asarray(children.hidden_mask).sum(-1) >= 2)  # min_hidden repair


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--algorithm", "nsga3"], ["--algorithm", "nsga3", "pymoo_nsga2"]),
        (["--algorithm", "nsga2", "--set", "crossover_rate=0.5"], ["--set", "crossover_rate", "crossover_prob"]),
        (["--algorithm", "nsga2", "--set", "crossover_prob=1.5"], ["crossover_prob", "[0, 1]"]),
        (["--algorithm", "nsga2", "--set", "tournament=crowded"], ["tournament", "'crowded'", "int"]),
        (["--algorithm", "nsga2", "--set", "eliminate_duplicates=maybe"], ["eliminate_duplicates", "'maybe'"]),
        (["--set", "parent_selection=2"], ["parent_selection", "pareto", "extremes"]),
        (["--set", "crossover_prob=0.5"], ["--set", "crossover_prob", "crossover_rate"]),  # a PDEParams field
        (["--algorithm", "pymoo_nsga2", "--set", "crossover_prob=0.5"], ["--set", "pymoo_nsga2"]),
    ],
)
def test_benchmark_bad_algorithm_flags_are_one_line(argv, words, tmp_path, capsys) -> None:
    if "pymoo_nsga2" in argv and importlib.util.find_spec("pymoo") is None:
        words = ["pymoo", "not installed"]
    with pytest.raises(SystemExit) as stop:
        benchmark([*argv, "--json", str(tmp_path / "z.json")])
    err = capsys.readouterr().err
    assert stop.value.code == 2 and all(word in err for word in words), err
    assert not (tmp_path / "z.json").exists()


def test_benchmark_takes_codes_by_name() -> None:
    """--set parent_selection=extremes, tournament=rank: names for the integer codes."""
    from pde.benchmark_run import parse_overrides
    from pde.params import PARENT_SELECTIONS, PDEParams

    assert parse_overrides(["parent_selection=extremes"]) == PDEParams(parent_selection=1)
    assert PARENT_SELECTIONS[1] == "extremes"
    params = parse_overrides(["tournament=rank", "eliminate_duplicates=false"], nsga2.NSGA2Params)
    assert params.tournament == nsga2.TOURNAMENTS.index("rank") and params.eliminate_duplicates is False


@pytest.mark.slow
@needs_pymoo
def test_zdt1_hypervolume_matches_pymoo_at_equal_evaluations(tmp_path) -> None:
    """Population 100, 250 generations (25 100 evaluations), 3 runs each: our NSGA-II's mean hypervolume at
    (1.1, 1.1) within 0.003 of pymoo's NSGA2. Measured over 10 runs each (benchmarks/zdt1_nsga2.md): 0.8695 and
    0.8697, standard deviations 0.0004 and 0.0002; our PDE, at the same budget, 0.8613: a different optimiser
    fails this test."""
    results = {}
    for algorithm in ("nsga2", "pymoo_nsga2"):
        out = tmp_path / f"{algorithm}.json"
        argv = ["--algorithm", algorithm, "--generations", "250", "--runs", "3", "--progress-every", "250"]
        benchmark([*argv, "--json", str(out)])
        results[algorithm] = json.loads(out.read_text())
    ours, theirs = (results[a]["per_run_hypervolume"]["mean"] for a in ("nsga2", "pymoo_nsga2"))
    assert results["nsga2"]["evaluations"] == results["pymoo_nsga2"]["evaluations"] == 100 * 251
    assert abs(ours - theirs) < 0.003, (ours, theirs)
