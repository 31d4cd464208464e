"""The MJX rollout: walls hold, batching is exact, keys decide the noise, variants never recompile, NaN is caught.

One evaluator is compiled for the module (compiles dominate on a 2-core CPU) and every test reuses it.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from mujoco import mjx

from mjx_khepera._src.config import static_part
from mjx_khepera._src.episode.model_params import model_params
from mjx_khepera._src.episode.rollout import evaluate, rollout
from mjx_khepera._src.sim.arena import World, arena_boxes, box_clearance, compile_model, make_world, stack_worlds
from mjx_khepera._src.tasks import task_of
from pde.genome import init_population
from tests.conftest import small_env

CFG = small_env(episode_s=12.8)
STATIC, PARAMS = static_part(CFG), model_params(CFG)
RECORD_EVERY = 4
SHIFTS = {
    "original": (0.0, 0.0),
    "X+0.05": (0.0, 0.05),
    "X-0.05": (0.0, -0.05),
    "Z+0.05": (-0.05, 0.0),
    "Z-0.05": (0.05, 0.0),
}
STARTS = ("TL", "TR", "BL", "BR", "CO")
TRACES = {"count": 0}


@jax.jit
def _counted_evaluate(key, model, genomes, worlds, params):
    TRACES["count"] += 1
    return evaluate(key, model, genomes, worlds, params, STATIC, RECORD_EVERY)


def EVALUATE(key, model, genomes, worlds, params=PARAMS):  # noqa: N802 (the module's one compiled evaluator)
    return _counted_evaluate(key, model, genomes, worlds, params)


@pytest.fixture(scope="module")
def model() -> mjx.Model:
    return mjx.put_model(compile_model(CFG))


def all_variants(source: tuple[str, ...] = ("S_WALL",)) -> World:
    """Every start pose in every obstacle variant (and without obstacles): 5 x 6 = 30 worlds."""
    worlds = [
        make_world(CFG, start=s, obstacle_shift=shift, source=source) for s in STARTS for shift in SHIFTS.values()
    ]
    worlds += [make_world(CFG, start=s, obstacles=False, source=source) for s in STARTS]
    return stack_worlds(worlds)


def genomes_for(worlds: World, seed: int = 0):
    """Random genomes (scaled up so that many drive hard into walls), one per world, with all units on in half."""
    n = worlds.start_pose.shape[0]
    pop = init_population(jax.random.key(seed), n, task_of(CFG).num_inputs, CFG.controller.num_hidden, 2)
    return pop._replace(w_out=pop.w_out * 3.0, hidden_mask=pop.hidden_mask.at[::2].set(True))


@pytest.fixture(scope="module")
def episodes(model):
    worlds = all_variants()
    genomes = genomes_for(worlds)
    stats, trajectory = EVALUATE(jax.random.key(1), model, genomes, worlds)
    return worlds, genomes, stats, trajectory


def test_robot_never_passes_through_walls_or_obstacles(episodes):
    """Walls that stop the robot (the default): a pose that would touch a box is never taken, so the body never
    overlaps one (to float32 rounding)."""
    worlds, _, stats, trajectory = episodes
    assert trajectory.shape == (30, 1 + CFG.sim.num_control_steps // RECORD_EVERY, 3)
    radius = CFG.robot.body_radius
    for i in range(30):
        boxes = np.asarray(arena_boxes(np, CFG.arena, np.asarray(worlds.obstacle_xy[i])))
        points = np.asarray(trajectory[i, :, :2])
        assert np.all(np.abs(points) < 0.5 - radius + 1e-5), f"world {i} left the arena"
        assert box_clearance(points, boxes).min() > radius - 1e-5, f"world {i} entered a box"
    # The test is not vacuous: many robots end pressed against something.
    touching = [
        box_clearance(
            np.asarray(stats.final_pose[i, :2]),
            np.asarray(arena_boxes(np, CFG.arena, np.asarray(worlds.obstacle_xy[i]))),
        )
        < radius + 3e-3
        for i in range(30)
    ]
    assert sum(touching) >= 5


def test_random_genomes_never_give_nan(episodes):
    _, _, stats, trajectory = episodes
    assert not np.any(stats.diverged)
    assert np.all(np.isfinite(stats.fitness)) and np.all(np.isfinite(trajectory))


def test_same_key_same_result_other_key_other_noise(model, episodes):
    worlds, genomes, stats, _ = episodes
    again, _ = EVALUATE(jax.random.key(1), model, genomes, worlds)
    other, _ = EVALUATE(jax.random.key(2), model, genomes, worlds)
    np.testing.assert_array_equal(again.final_pose, stats.final_pose)
    np.testing.assert_array_equal(again.fitness, stats.fitness)
    assert np.mean(np.abs(np.asarray(other.final_pose - stats.final_pose)) > 1e-6) > 0.5


def test_variants_and_traced_settings_never_recompile(model, episodes):
    worlds, genomes, stats, _ = episodes
    before = TRACES["count"]
    shifted = worlds._replace(obstacle_xy=worlds.obstacle_xy + 0.01, start_pose=worlds.start_pose[::-1])
    moving = all_variants(source=("TL",))
    for variant in (shifted, moving):
        jax.block_until_ready(EVALUATE(jax.random.key(3), model, genomes, variant))
    world = PARAMS.world._replace(
        light_intensity=PARAMS.world.light_intensity * 3, slip_noise=PARAMS.world.slip_noise * 0
    )
    other = PARAMS._replace(
        world=world, controller=PARAMS.controller._replace(hidden_activation=~PARAMS.controller.hidden_activation)
    )
    changed, _ = EVALUATE(jax.random.key(1), model, genomes, worlds, other)
    assert TRACES["count"] == before == 1
    assert not np.allclose(changed.fitness, stats.fitness)  # the settings did reach the rollout


def test_forced_divergence_is_flagged(model, episodes):
    worlds, genomes, stats, _ = episodes
    poisoned = genomes._replace(w_out=genomes.w_out.at[3].set(jnp.nan), hidden_mask=genomes.hidden_mask.at[3].set(True))
    result, _ = EVALUATE(jax.random.key(1), model, poisoned, worlds)
    assert bool(result.diverged[3]) and np.isnan(result.fitness[3])
    others = np.arange(30) != 3
    assert not np.any(result.diverged[others])
    np.testing.assert_array_equal(result.fitness[others], stats.fitness[others])


def test_vmap_equals_loop_over_members(model, episodes):
    worlds, genomes, stats, trajectory = episodes
    keys = jax.random.split(jax.random.key(1), 30)  # evaluate's own split: one key per episode
    single = jax.jit(functools.partial(rollout, cfg=STATIC, record_every=RECORD_EVERY))
    for i in (0, 7, 29):
        pick = lambda tree: jax.tree.map(lambda x: x[i], tree)  # noqa: B023
        one, path = single(keys[i], model, pick(genomes), pick(worlds), PARAMS)
        np.testing.assert_allclose(one.fitness, stats.fitness[i], rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(path, trajectory[i], atol=1e-5)
        np.testing.assert_allclose(path[0], worlds.start_pose[i], atol=1e-6)


@pytest.mark.slow
def test_jit_equals_no_jit(model):
    cfg = small_env(episode_s=0.64)
    world = jax.tree.map(jnp.asarray, make_world(cfg, start="TR"))
    genome = jax.tree.map(lambda x: x[0], init_population(jax.random.key(5), 1, 9, 15, 2))
    genome = genome._replace(w_out=genome.w_out * 3.0)
    short_model = mjx.put_model(compile_model(cfg))
    params = model_params(cfg)
    jitted, _ = jax.jit(functools.partial(rollout, cfg=static_part(cfg)))(
        jax.random.key(4), short_model, genome, world, params
    )
    eager, _ = rollout(jax.random.key(4), short_model, genome, world, params, cfg)
    for a, b in zip(jax.tree.leaves(jitted), jax.tree.leaves(eager)):
        np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6)


def test_first_reach_time_and_time_in_source_match_hand_computation(model, episodes):
    """Full speed south from (0.1, 0): the 0.3 m emitter range around (0, -0.45) starts at y = -0.1672, i.e.
    0.1672 m / 0.075 m/s = 2.23 s in; the robot then stays inside, pressed against the south wall."""
    worlds, genomes, _, _ = episodes
    worlds = worlds._replace(start_pose=jnp.asarray(worlds.start_pose).at[0].set(jnp.array([0.1, 0.0, -jnp.pi / 2])))
    full_speed = genomes._replace(
        w_in=genomes.w_in.at[0].set(0.0),
        w_out=genomes.w_out.at[0].set(3.0),
        hidden_mask=genomes.hidden_mask.at[0].set(True),
    )
    stats, _ = EVALUATE(jax.random.key(1), model, full_speed, worlds)
    expected = 0.1672 / (CFG.robot.max_wheel_speed * CFG.robot.wheel_radius)
    assert abs(float(stats.first_reach_s[0, 0]) - expected) < 0.15
    np.testing.assert_allclose(stats.time_in_source_s[0], CFG.sim.episode_s - stats.first_reach_s[0, 0], atol=0.07)
    assert float(stats.terms.signal[0]) > 1.0 and float(stats.fitness[0]) > 0.0
