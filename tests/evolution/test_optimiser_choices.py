"""The optimiser's choices as the experiment reads them: NSGA-II through the registry for a generation of the robot
experiment (smoke-sized) with its checkpoint round trip, and `optimiser.params` (each algorithm's defaults by
keyword: traced, sweepable, validated with a message naming the key; the flat keys of earlier configs still work)."""

from __future__ import annotations

import jax
import numpy as np
import pytest

from mjx_khepera._src.config import ConfigError
from mjx_khepera._src.evolution import checkpoint
from mjx_khepera._src.evolution import generation as evolve
from mjx_khepera._src.evolution.algorithms import get
from mjx_khepera._src.evolution.settings import run_plan, run_settings
from mjx_khepera._src.experiment import load_experiment
from pde.baselines import nsga2
from pde.params import PARENT_SELECTIONS

TINY = ["env.sim.episode_s=1.28", "optimiser.population=8", "optimiser.repeats=2"]


def plain(x):
    return jax.random.key_data(x) if jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key) else x


def members(tree, r: int) -> list[bytes]:
    """Repeat r's members of a batched population, each as the bytes of all its genes, sorted (order-free)."""
    leaves = [np.asarray(leaf[r]).reshape(leaf.shape[1], -1) for leaf in jax.tree.leaves(tree)]
    return sorted(b"".join(leaf[i].tobytes() for leaf in leaves) for i in range(leaves[0].shape[0]))


@pytest.mark.slow
def test_nsga2_runs_generations_of_the_robot_experiment_through_the_registry(tmp_path) -> None:
    cfg = load_experiment("configs/smoke.yaml", TINY + ["optimiser.algorithm=nsga2"])
    entry = get("nsga2")
    assert entry.label == "NSGA-II (baseline)"
    generation, settings = evolve.make_generation(cfg), run_settings(run_plan(cfg))
    start = evolve.init_evolution(run_plan(cfg))
    first, _ = generation(start, settings)
    # The initial population (step 2.0, clipped into the bounds) was evaluated; the survivors are exactly it.
    assert np.all(np.isfinite(np.asarray(first.objectives)))
    survivors, objectives = evolve.run_population(first, entry.algorithm)
    assert all(members(survivors, r) == members(first.evaluated, r) for r in range(2))  # the same members
    assert np.asarray(objectives).shape == (2, 8, 2)
    bound = entry.params(cfg.optimiser).high
    children = first.population
    assert np.all(np.abs(np.asarray(children.w_in)) <= bound)
    assert np.all(np.asarray(children.hidden_mask).sum(-1) >= cfg.optimiser.min_hidden)
    assert not np.array_equal(np.asarray(children.w_in), np.asarray(first.evaluated.w_in))  # offspring are new
    # The second generation merges the offspring with the survivors; a checkpoint in between changes nothing.
    checkpoint.save_checkpoint(tmp_path / "c.npz", first, [], cfg)
    loaded, _ = checkpoint.load_checkpoint(tmp_path / "c.npz", cfg)
    second, _ = generation(first, settings)
    again, _ = generation(loaded, settings)
    for a, b in zip(jax.tree.leaves(second), jax.tree.leaves(again)):
        np.testing.assert_array_equal(np.asarray(plain(a)), np.asarray(plain(b)))
    survivors, objectives = evolve.run_population(second, entry.algorithm)
    merged = np.concatenate([np.asarray(first.objectives), np.asarray(second.objectives)], axis=1)
    for r in range(2):  # every survivor is one of the 2P merged members, with the objectives it was scored with
        rows = {tuple(row) for row in merged[r]}
        assert all(tuple(row) in rows for row in np.asarray(objectives[r]))


def test_parent_selection_is_traced_and_sweepable() -> None:
    sweep = "sweep=[{optimiser.parent_selection: pareto}, {optimiser.parent_selection: extremes}]"
    swept = load_experiment("configs/smoke.yaml", TINY + [sweep])
    codes = np.asarray(run_settings(run_plan(swept)).algorithm.parent_selection)
    np.testing.assert_array_equal(codes, [PARENT_SELECTIONS.index(s) for s in ["pareto"] * 2 + ["extremes"] * 2])
    assert codes.dtype == np.int32  # a traced array, not a static choice: the variants share one program


NSGA2 = ["optimiser.algorithm=nsga2"]


def test_params_are_the_defaults_with_the_configs_fields_by_keyword() -> None:
    cfg = load_experiment("configs/smoke.yaml", NSGA2 + ["optimiser.params={crossover_eta: 30, tournament: rank}"])
    params = get("nsga2").params(cfg.optimiser)
    assert params == nsga2.NSGA2Params()._replace(crossover_eta=30.0, tournament=1, min_hidden=1)
    assert isinstance(params.crossover_eta, float)  # an integer in YAML: the default's type
    swept = load_experiment("configs/smoke.yaml", NSGA2 + ["sweep=[{optimiser.params.crossover_eta: 30}]"])
    assert swept.sweep == ({"optimiser.params.crossover_eta": 30},)  # any field of the algorithm's params


def test_nsga2_settings_reach_its_params_and_sweep() -> None:
    second = "{optimiser.nsga2_tournament: rank, optimiser.nsga2_weight_bound: 4}"
    sweep = f"sweep=[{{optimiser.nsga2_tournament: dominance}}, {second}]"
    cfg = load_experiment("configs/smoke.yaml", TINY + ["optimiser.algorithm=nsga2", sweep])
    params = run_settings(run_plan(cfg)).algorithm
    assert isinstance(params, nsga2.NSGA2Params)
    np.testing.assert_array_equal(np.asarray(params.tournament), [0, 0, 1, 1])
    np.testing.assert_array_equal(np.asarray(params.high), [10.0, 10.0, 4.0, 4.0])
    np.testing.assert_array_equal(np.asarray(params.low), -np.asarray(params.high))
    assert np.asarray(params.high).dtype == np.float32  # an integer bound in YAML: the same traced dtype


@pytest.mark.parametrize(
    "overrides, words",
    [
        (["optimiser.params.parent_selection=optimal"], ["optimiser.params.parent_selection", "'optimal'", "pareto"]),
        (["optimiser.parent_selection=optimal"], ["optimiser.params.parent_selection", "extremes"]),  # the old key
        (["optimiser.params.tournament=crowding"], ["optimiser.params", "'tournament'", "not a param of pde"]),
        (NSGA2 + ["optimiser.params.tournament=crowding"], ["optimiser.params.tournament", "dominance", "rank"]),
        (NSGA2 + ["optimiser.nsga2_weight_bound=0"], ["optimiser.params.low, high", "low < high"]),
        (NSGA2 + ["optimiser.params.crossover_prob=1.5"], ["optimiser.params.crossover_prob", "[0, 1]"]),
        (NSGA2 + ["optimiser.nsga2_mutation_eta=-1"], ["optimiser.params.mutation_eta", "positive"]),
        (NSGA2 + ["optimiser.params.eliminate_duplicates=1"], ["eliminate_duplicates", "expected bool"]),
    ],
)
def test_bad_optimiser_choices_are_named(overrides: list[str], words: list[str]) -> None:
    with pytest.raises(ConfigError) as error:
        load_experiment("configs/smoke.yaml", overrides)
    assert all(word in str(error.value) for word in words), str(error.value)
