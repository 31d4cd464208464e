"""replay: the Pareto controllers reloaded from genomes.npz are the pipeline's, fittest_first is a sorted permutation,
replay hands assess every final member with the pipeline's key, the readings pick what they say, and animate writes
the GIF it says.

No MJX compile here: the real replay runs in notebooks 02 and 03 (tests/test_notebooks.py).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from PIL import Image

import pde
from mjx_khepera._src.experiment import assess, load_experiment, records, retest
from mjx_khepera._src.sim.arena import make_world
from tests.conftest import small_env

RUNS, MEMBERS = 2, 6


@pytest.fixture
def evolved(key, tmp_path):
    """A fake final evolution (2 runs x 6 members) with ties and a NaN, saved as the pipeline saves it."""
    keys = jax.random.split(key, RUNS)
    population = jax.vmap(lambda k: pde.init_population(k, MEMBERS, 9, 15, 2, min_hidden=1))(keys)
    objectives = np.array(
        [
            [[-0.5, 3], [-0.9, 7], [-0.5, 3], [np.nan, 1], [-0.2, 1], [-0.1, 9]],
            [[-0.7, 2], [-0.7, 2], [-0.8, 5], [-0.3, 4], [-0.95, 11], [-0.0, 1]],
        ],
        np.float32,
    )
    controllers = assess.pareto_controllers(population, objectives)
    path = tmp_path / "genomes.npz"
    records.save_genomes(path, population, objectives, controllers)
    return path, controllers


def test_load_controllers_gives_the_pipelines_controllers(evolved):
    path, expected = evolved
    loaded = retest.load_controllers(path)
    for got, want in zip(jax.tree.leaves(loaded), jax.tree.leaves(expected)):
        np.testing.assert_array_equal(np.asarray(got), np.asarray(want))


def test_fittest_first_is_a_permutation_sorted_by_fitness_then_fewer_hidden_units(evolved):
    _, controllers = evolved
    ranked = retest.fittest_first(controllers)
    assert sorted(zip(ranked.run, ranked.member)) == sorted(zip(controllers.run, controllers.member))
    keys = list(zip(-ranked.fitness, ranked.hidden))
    assert keys == sorted(keys)
    for i, (r, m) in enumerate(zip(ranked.run, ranked.member)):  # each genome moved with its own row
        j = np.nonzero((controllers.run == r) & (controllers.member == m))[0][0]
        np.testing.assert_array_equal(ranked.genomes.w_in[i], controllers.genomes.w_in[j])


def test_replay_runs_assess_over_every_member_keeping_every_path_with_the_pipelines_key(evolved, monkeypatch):
    path, _ = evolved
    population, objectives = retest.load_final(path)
    cfg = load_experiment(None, ["seed=3", "env.sim.episode_s=3.2"])
    seen = {}
    monkeypatch.setattr(retest, "mjx_model", lambda env: "model")

    def assess(k, model, population, objectives, settings, plan):
        return seen.update(k=k, cfg=plan.cfg, objectives=objectives) or "done"

    monkeypatch.setattr(retest.assess, "assess", assess)
    assert retest.replay(cfg, population, objectives) == "done"
    assert seen["cfg"].evaluation.num_trajectories == RUNS * MEMBERS
    assert seen["cfg"] == dataclasses.replace(cfg, evaluation=seen["cfg"].evaluation)  # nothing else changed
    np.testing.assert_array_equal(seen["objectives"], objectives)
    np.testing.assert_array_equal(jax.random.key_data(seen["k"]), jax.random.key_data(jax.random.key(10_003)))


def test_readings_pick_the_front_the_papers_step_3_2_set_and_the_population(evolved):
    path, _ = evolved
    _, objectives = retest.load_final(path)
    masks = assess.reading_masks(objectives)
    # run 1: fittest -0.9 (member 1); fewest hidden 1 among finite (member 4; member 3 is NaN, never tested)
    # run 2: fittest -0.95 (member 4); fewest hidden 1 (member 5)
    assert masks["paper"].tolist() == [
        [False, True, False, False, True, False],
        [False, False, False, False, True, True],
    ]
    # the front (dominance, duplicates once): run 1 -0.9/7, -0.5/3 (first copy), -0.2/1; run 2 adds -0.7/2, -0.8/5
    assert masks["front"].tolist() == [
        [True, True, False, False, True, False],
        [True, False, True, False, True, True],
    ]
    assert masks["population"].tolist() == [[True, True, True, False, True, True], [True] * 6]
    assert not (masks["paper"] & ~masks["population"]).any() and not (masks["front"] & ~masks["population"]).any()


def test_readings_count_ties_and_duplicates_of_the_paper_set():
    objectives = np.array([[[-0.9, 4], [-0.9, 4], [-0.3, 1], [-0.4, 1], [-0.5, 2]]], np.float32)
    masks = assess.reading_masks(objectives)
    assert masks["paper"].tolist() == [[True, True, True, True, False]]  # both fittest copies, both 1-unit members
    assert masks["front"].tolist() == [[True, False, False, True, True]]  # one copy; -0.3/1 dominated by -0.4/1


@pytest.mark.parametrize("moving", [False, True], ids=["static source", "moving source"])
def test_animate_writes_a_gif_of_the_frames_asked_for(tmp_path, moving):
    cfg = small_env()
    if moving:
        arena = dataclasses.replace(cfg.arena, source=("TL", "BR"), source_period_s=1.0)
        cfg = dataclasses.replace(cfg, arena=arena)
    world = make_world(cfg)
    t = np.linspace(0.0, 1.0, 60)[:, None]
    path = jnp.asarray(np.hstack([0.3 * t - 0.15, 0.2 * t, 2.0 * t]))  # (60, 3) poses
    gif = retest.animate(cfg, world, path, tmp_path / "a" / "episode.gif", record_period_s=0.064, frames=12)
    with Image.open(gif) as image:
        assert image.format == "GIF" and image.n_frames == 12
    short = retest.animate(cfg, world, path[:5], tmp_path / "short.gif", record_period_s=0.064, frames=12)
    with Image.open(short) as image:
        assert image.n_frames == 5  # never more frames than poses


def test_a_replay_draws_as_many_paths_as_its_run_drew():
    """replay keeps every controller's path (for the notebooks' GIFs); its figures keep the run's count of them,
    fittest first, and every robustness panel whole."""
    from mjx_khepera._src.reporting.results import PathLabels, PathPanel, PlottedPaths  # noqa: PLC0415

    world = make_world(small_env())
    paths = np.arange(5 * 4 * 3, dtype=float).reshape(5, 4, 3)
    start = (PathPanel("TL", world, paths[:1]),)
    names = [f"run {i}" for i in range(5)]
    plotted = PlottedPaths(PathPanel("evolution", world, paths), start, (), PathPanel("moving", world, paths),
                           PathLabels(names, names[:1], names))  # fmt: skip
    shown = plotted.fittest(2)
    np.testing.assert_array_equal(shown.tests.paths, paths[:2])
    np.testing.assert_array_equal(shown.moving_source.paths, paths[:2])
    assert shown.labels == PathLabels(names[:2], names[:1], names[:2])
    assert shown.start_positions == start and shown.tests.world is world
    assert plotted.fittest(2)._replace(moving_source=None).fittest(1).moving_source is None
