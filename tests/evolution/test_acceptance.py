"""PDE's acceptance on the robot (`optimiser.params.acceptance`): a child takes a slot only if, scored on its main
parent's episodes, it dominates that parent as the parent scored in step 3.1; the parents stay; the log counts the
evaluations and the slots left vacant; a vacant slot is never tested."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import pde
from mjx_khepera._src.evolution import generation as evolve
from mjx_khepera._src.evolution.settings import run_plan, run_settings
from mjx_khepera._src.experiment import load_experiment
from mjx_khepera._src.experiment.pipeline import run_experiment
from mjx_khepera._src.reporting.csv_files import read_generations
from mjx_khepera._src.sim.arena import mjx_model
from pde.pareto import dominates

TINY = ["env.sim.episode_s=1.28", "optimiser.population=8", "optimiser.repeats=2"]
ACCEPT = ["optimiser.params.acceptance=dominates", "optimiser.params.max_rounds=3"]


def one_repeat(tree, r: int = 0):
    return jax.tree.map(lambda x: x[r], tree)


@pytest.mark.slow
def test_a_placed_child_beats_its_main_parent_on_the_parents_episodes():
    cfg = load_experiment("configs/smoke.yaml", TINY + ACCEPT)
    plan, settings, model = run_plan(cfg), run_settings(run_plan(cfg)), mjx_model(cfg.env)
    e = evolve.init_evolution(plan)
    scores, episodes = evolve.objectives(jax.random.split(jax.random.key(0), 2), model, e.population, settings, cfg.env)
    r_settings, r_episodes, population, objectives = (one_repeat(x) for x in (settings, episodes, e.population, scores))
    evaluate = evolve.trial_evaluator(model, r_settings, r_episodes, cfg.env)
    new, info = jax.jit(lambda k: pde.step(k, population, objectives, r_settings.algorithm, evaluate=evaluate))(
        jax.random.key(1)
    )
    kept, vacant = np.asarray(info.parent_mask), np.asarray(info.placement.vacant)
    for old, now in zip(jax.tree.leaves(population), jax.tree.leaves(new)):
        np.testing.assert_array_equal(np.asarray(now)[kept], np.asarray(old)[kept])
    placed, main = ~kept & ~vacant, np.asarray(info.parent_indices)[:, 0]
    assert placed.any()
    replayed = jax.jit(evaluate)(jax.random.key(2), new, jnp.asarray(np.where(placed, main, -1), jnp.int32))
    better = dominates(jnp.asarray(replayed)[placed], objectives[main[placed]])
    assert bool(jnp.all(better))
    assert 1 <= int(info.rounds) <= 3 and int(info.evaluations) == 8 * int(info.rounds)


@pytest.mark.slow
def test_a_run_with_acceptance_logs_its_evaluations_and_tests_members_only(tmp_path):
    more = ["optimiser.generations=2", "optimiser.params.max_rounds=1"]
    cfg = load_experiment("configs/smoke.yaml", TINY + ACCEPT + more)
    summary = run_experiment(cfg, tmp_path / "run", progress=False)
    rows = read_generations(tmp_path / "run" / "generations.csv")
    assert all(row.evaluations >= 8 for row in rows) and any(row.evaluations > 8 for row in rows)
    assert any(row.vacant > 0 for row in rows)  # one round leaves slots vacant
    with np.load(tmp_path / "run" / "genomes.npz") as f:
        members = np.all(np.isfinite(f["objectives"]), -1)
    assert summary.readings["population"].controllers == int(members.sum()) < 2 * 8


@pytest.mark.slow
def test_refill_rounds_scored_in_one_rollout_give_the_same_generations():
    """optimiser.refill_rounds_per_call: the robot's refill rounds bred and scored together (one rollout of three
    rounds' children) give the generations of one round a rollout, bit for bit on this CPU."""

    def two_generations(rounds_per_call: int):
        cfg = load_experiment(
            "configs/smoke.yaml", TINY + ACCEPT + [f"optimiser.refill_rounds_per_call={rounds_per_call}"]
        )
        plan = run_plan(cfg)
        e, settings, generation = evolve.init_evolution(plan), run_settings(plan), evolve.make_generation(cfg)
        logs = []
        for _ in range(2):
            e, log = generation(e, settings)
            logs.append(log)
        return e, logs

    (one, one_logs), (together, together_logs) = two_generations(1), two_generations(3)
    assert int(np.max(one_logs[0].evaluations)) > 8  # refill rounds ran
    for a, b in zip(jax.tree.leaves((one, one_logs)), jax.tree.leaves((together, together_logs))):
        if jnp.issubdtype(a.dtype, jax.dtypes.prng_key):
            a, b = jax.random.key_data(a), jax.random.key_data(b)
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
