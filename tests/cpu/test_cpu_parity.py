"""The CPU version against the MJX rollout: same episodes, same results, to stated tolerances.

Noise off, 10 worlds (every start pose with the robustness obstacles, and without them), genomes scaled so that
many drive into walls, 6.4 s episodes, paths recorded every control step. MJX is float32, MuJoCo C float64:
- paths before a robot's first contact agree within POSITION_TOL (m) and HEADING_TOL (rad) (measured here:
  1.7e-6 m and 1.5e-5 rad; over 60 s episodes 1e-4 m and 4e-3 rad, the latter for robots spinning to headings
  of hundreds of rad, where float32 rounding of the heading itself is 1e-5 rad a step);
- whole episodes, paired (noise off, so the same episode on both): every fitness within FITNESS_TOL (measured
  9.5e-6), the same success outcome and first-reach time (to the control step) in every episode, the same
  divergence flags and term means.
One MJX evaluator is compiled for the module (10-15 s on 2 cores).
"""

from __future__ import annotations

import functools

import jax
import numpy as np
import pytest
from mujoco import mjx

from mjx_khepera._src import cpu
from mjx_khepera._src.config import (
    ArenaConfig,
    EnvConfig,
    ObstacleConfig,
    RobotConfig,
    SimConfig,
    TaskConfig,
    static_part,
)
from mjx_khepera._src.cpu import agreement as parity
from mjx_khepera._src.episode import rollout
from mjx_khepera._src.episode.model_params import model_params
from mjx_khepera._src.sim.arena import compile_model, make_world, stack_worlds
from mjx_khepera._src.tasks import task_of
from pde.genome import init_population

OBSTACLES = (
    ObstacleConfig(center=(-0.1, -0.15), half_size=(0.12, 0.025)),
    ObstacleConfig(center=(0.25, -0.3), half_size=(0.025, 0.1)),
)
CONFIGS = {
    contact: EnvConfig(
        robot=RobotConfig(wall_contact=contact, max_acceleration=50.0),  # a ramp (0.2 s to full speed) is compared too
        arena=ArenaConfig(obstacles=OBSTACLES),
        sim=SimConfig(episode_s=6.4, noise=False),
    ).validate()
    for contact in ("slide", "stop", "solver")
}
CFG = CONFIGS["stop"]
STARTS = ("TL", "TR", "BL", "BR", "CO")
POSITION_TOL, HEADING_TOL, FITNESS_TOL = 2e-5, 5e-4, 1e-4


def worlds_and_genomes(cfg: EnvConfig, seed: int = 0):
    """(2, 5) batch: row 0 with obstacles (shifted), row 1 without; random genomes pushed towards the walls."""
    worlds = [make_world(cfg, start=s, obstacle_shift=(0.0, 0.05)) for s in STARTS]
    worlds += [make_world(cfg, start=s, obstacles=False) for s in STARTS]
    worlds = jax.tree.map(lambda x: x.reshape((2, 5) + x.shape[1:]), stack_worlds(worlds))
    population = init_population(jax.random.key(seed), 10, task_of(cfg).num_inputs, cfg.controller.num_hidden, 2)
    population = population._replace(w_out=population.w_out * 3.0, hidden_mask=population.hidden_mask.at[::2].set(True))
    return worlds, jax.tree.map(lambda x: np.asarray(x).reshape((2, 5) + x.shape[1:]), population)


def mjx_evaluate(cfg: EnvConfig, genomes, worlds):
    evaluate = jax.jit(functools.partial(rollout.evaluate, cfg=static_part(cfg), record_every=1))
    out = evaluate(jax.random.key(0), mjx.put_model(compile_model(cfg)), genomes, worlds, model_params(cfg))
    return jax.tree.map(np.asarray, out)


@pytest.fixture(scope="module")
def sim():
    s = cpu.make_sim(CFG, mode="threads")  # processes cost a few seconds to spawn: one test checks them
    yield s
    cpu.close_sim(s)


@pytest.fixture(scope="module", params=[pytest.param(n, marks=[pytest.mark.slow] * (n == "solver")) for n in CONFIGS])
def episodes(request):
    """Every wall model: "slide" and "stop" (MuJoCo's collision detection decides each move) and "solver"
    (MuJoCo steps)."""
    cfg = CONFIGS[request.param]
    worlds, genomes = worlds_and_genomes(cfg, seed=2)  # 3 episodes touch a wall or obstacle, 2-3 reach the source
    s = cpu.make_sim(cfg, mode="threads")
    try:
        cpu_out = cpu.evaluate(0, s, genomes, worlds, model_params(cfg), cfg, record_every=1)
    finally:
        cpu.close_sim(s)
    return cfg, worlds, genomes, mjx_evaluate(cfg, genomes, worlds), cpu_out


def test_same_shapes_as_mjx(episodes):
    _, _, _, (mjx_stats, mjx_path), (cpu_stats, cpu_path) = episodes
    assert cpu_path.shape == mjx_path.shape == (2, 5, 1 + CFG.sim.num_control_steps, 3)
    for name, a, b in zip(rollout.EpisodeStats._fields, jax.tree.leaves(mjx_stats), jax.tree.leaves(cpu_stats)):
        assert np.shape(a) == np.shape(b), name


def test_contact_free_paths_match(episodes):
    cfg, worlds, _, (_, mjx_path), (_, cpu_path) = episodes
    agreement = parity.trajectory_agreement(mjx_path, cpu_path, worlds, cfg)
    assert agreement.episodes_with_contact >= 3, "the test must cover robots that reach walls or obstacles"
    assert agreement.poses_compared > 0.3 * 10 * cpu_path.shape[-2]
    assert agreement.contact_free_max_position_m < POSITION_TOL
    assert agreement.contact_free_max_heading_rad < HEADING_TOL


def test_episode_statistics_match(episodes):
    cfg, _, _, (mjx_stats, _), (cpu_stats, _) = episodes
    agreement = parity.paired_agreement(mjx_stats, cpu_stats)
    assert 0 < agreement.success_rate.cpu < 1, "the test must cover successes and failures"
    assert agreement.fitness_max_abs_diff < FITNESS_TOL
    assert agreement.success_agreement == 1.0
    assert agreement.first_reach_max_abs_diff_s <= cfg.sim.control_period + 1e-6
    np.testing.assert_array_equal(mjx_stats.diverged, cpu_stats.diverged)
    np.testing.assert_array_equal(mjx_stats.hidden_units, cpu_stats.hidden_units)
    np.testing.assert_allclose(np.stack(cpu_stats.terms), np.stack(mjx_stats.terms), atol=FITNESS_TOL)


PHOTO = EnvConfig(
    arena=ArenaConfig(source_period_s=1.28),
    sim=SimConfig(episode_s=6.4, noise=False),
    task=TaskConfig(behaviour="phototaxis"),
).validate()


def test_phototaxis_moving_source_matches():
    """Light sensors and the schedule: a lamp moving TL -> TR -> BR -> BL -> CO every 1.28 s; first reach and
    time in the source area per segment, pair by pair."""
    worlds = stack_worlds([make_world(PHOTO, start=s, source=("TL", "TR", "BR", "BL", "CO")) for s in STARTS] * 2)
    population = init_population(jax.random.key(3), 10, task_of(PHOTO).num_inputs, PHOTO.controller.num_hidden, 2)
    population = population._replace(w_out=population.w_out * 3.0)
    mjx_stats, mjx_path = mjx_evaluate(PHOTO, population, worlds)
    sim = cpu.make_sim(PHOTO, mode="threads")  # no obstacles: another model
    try:
        cpu_stats, cpu_path = cpu.evaluate(0, sim, population, worlds, model_params(PHOTO), PHOTO, record_every=1)
    finally:
        cpu.close_sim(sim)
    paths = parity.trajectory_agreement(mjx_path, cpu_path, worlds, PHOTO)
    assert paths.contact_free_max_position_m < POSITION_TOL
    episodes = parity.paired_agreement(mjx_stats, cpu_stats)
    assert 0 < episodes.success_rate.cpu < 1, "the test must cover reached and missed segments"
    assert episodes.success_agreement == 1.0 and episodes.first_reach_max_abs_diff_s < 1e-6
    assert episodes.fitness_max_abs_diff < FITNESS_TOL and episodes.time_in_source_max_abs_diff_s < 1e-5


@pytest.mark.parametrize("mode", ["pool", pytest.param("processes", marks=pytest.mark.slow)])
def test_every_mode_gives_the_same_episodes(episodes, mode):
    cfg, worlds, genomes, _, (cpu_stats, _) = episodes
    other = cpu.make_sim(cfg, nthread=2, mode=mode, min_chunk=4)  # 10 worlds: two chunks where it cuts
    try:
        stats, _ = cpu.evaluate(0, other, genomes, worlds, model_params(cfg), cfg)
    finally:
        cpu.close_sim(other)
    np.testing.assert_array_equal(stats.final_pose, cpu_stats.final_pose)
    np.testing.assert_array_equal(stats.fitness, cpu_stats.fitness)


def test_noise_follows_the_seed(sim):
    noisy = EnvConfig(arena=CFG.arena, sim=SimConfig(episode_s=1.28, noise=True)).validate()
    worlds, genomes = worlds_and_genomes(noisy, seed=2)
    params = model_params(noisy)
    a, _ = cpu.evaluate(5, sim, genomes, worlds, params, noisy)
    b, _ = cpu.evaluate(5, sim, genomes, worlds, params, noisy)
    c, _ = cpu.evaluate(6, sim, genomes, worlds, params, noisy)
    np.testing.assert_array_equal(a.final_pose, b.final_pose)
    assert np.mean(np.abs(a.final_pose - c.final_pose) > 1e-9) > 0.5


def test_non_finite_genome_is_flagged_not_reset(sim):
    short = EnvConfig(arena=CFG.arena, sim=SimConfig(episode_s=0.64, noise=False)).validate()
    worlds, genomes = worlds_and_genomes(short)
    params = model_params(short)
    clean, _ = cpu.evaluate(0, sim, genomes, worlds, params, short)
    w_out = genomes.w_out.copy()
    w_out[0, 3] = np.nan
    poisoned, _ = cpu.evaluate(
        0, sim, genomes._replace(w_out=w_out, hidden_mask=genomes.hidden_mask | True), worlds, params, short
    )
    assert poisoned.diverged[0, 3] and np.isnan(poisoned.fitness[0, 3])
    assert np.isfinite(poisoned.final_pose[0, 3]).all()  # held still, never handed to MuJoCo as NaN
    assert poisoned.diverged.sum() == 1 and not clean.diverged.any()


def test_c_line_search_is_floored(sim):
    """C MuJoCo's line search with 1-2 iterations lets robots sink into walls where MJX's does not."""
    assert sim.model.opt.ls_iterations >= cpu.MIN_C_LS_ITERATIONS > CFG.sim.solver_ls_iterations


def test_ks_two_sample_extremes():
    same = np.linspace(0, 1, 50)
    assert parity.ks_two_sample(same, same) == (0.0, 1.0)
    d, p = parity.ks_two_sample(same, same + 2.0)
    assert d == 1.0 and p < 1e-10


def test_a_wedged_robot_keeps_its_place_on_both_backends():
    """Full speed east along the south wall into the 50 mm gap that the obstacle moved 5 cm south leaves (a 57 mm
    robot): both backends stop it at the gap's mouth (env.WEDGE_COSINE)."""
    from tests.conftest import small_env

    cfg = small_env(episode_s=3.84, noise=False, wall_contact="slide")
    world = make_world(cfg, start="CO", obstacle_shift=(0.0, -0.05))
    world = world._replace(start_pose=np.array([0.1, -0.5 + cfg.robot.body_radius, 0.0], np.float32))
    worlds = stack_worlds([world])
    genomes = init_population(jax.random.key(0), 1, task_of(cfg).num_inputs, cfg.controller.num_hidden, 2)
    genomes = genomes._replace(w_out=genomes.w_out * 0.0, b_out=genomes.b_out * 0.0 + 8.0)  # both wheels at full
    _, mjx_path = mjx_evaluate(cfg, genomes, worlds)
    sim = cpu.make_sim(cfg, mode="threads")
    try:
        _, cpu_path = cpu.evaluate(0, sim, genomes, worlds, model_params(cfg), cfg, record_every=1)
    finally:
        cpu.close_sim(sim)
    assert mjx_path[0, -1, 0] > mjx_path[0, 0, 0] + 0.02  # it drove east
    for path in (mjx_path, cpu_path):
        assert path[0, :, 0].max() < 0.175  # never into the gap (the obstacle's west face)
    # Contacts begin at a distance of 0 here, which float32 and float64 can judge apart for a step: the
    # paths may part by up to a slide step (2.6 mm), as at any contact (the tests above compare contact-free
    # paths).
    np.testing.assert_allclose(cpu_path[0, -1, :2], mjx_path[0, -1, :2], atol=3e-3)


def test_batched_wedge_test_is_env_wedged_pose_by_pose():
    """cpu.sim.wedged_each (the batch of near-wall poses at once) against env.wedged, one pose at a time: opposed
    pushes, a corner's perpendicular ones, a single push, padding that touches nothing."""
    from mjx_khepera._src.cpu.c_sim import wedged_each
    from mjx_khepera._src.sim.env import wedged

    rng = np.random.default_rng(0)
    push = rng.normal(size=(200, 4, 2)) * 1e-3
    touching = rng.random((200, 4)) < 0.6
    push = np.where(touching[..., None], push, 0.0)
    push[0, :2], touching[0] = [[1e-3, 0], [-1e-3, 0]], [True, True, False, False]  # a 50 mm gap's two sides
    push[1, :2], touching[1] = [[1e-3, 0], [0, 1e-3]], [True, True, False, False]  # a corner slides
    expected = [wedged(np, touching[k], push[k]) for k in range(len(push))]
    np.testing.assert_array_equal(wedged_each(touching, push), expected)
    assert expected[0] and not expected[1] and 0 < sum(expected) < len(expected)
