"""The Khepera's drive against WbDifferentialWheels.cpp (kinematic mode), and what a wall does to it."""

from __future__ import annotations

import dataclasses
import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from mujoco import mjx

from mjx_khepera._src.config import ArenaConfig, EnvConfig, RobotConfig, static_part
from mjx_khepera._src.episode.model_params import model_params
from mjx_khepera._src.sim import env, kinematics
from mjx_khepera._src.sim.arena import arena_boxes, box_clearance, compile_model, make_world
from tests.conftest import TWO_OBSTACLES, small_env

ROBOT = RobotConfig()
DT = 0.032  # Webots' basicTimeStep


def test_ramp_moves_each_wheel_by_max_acceleration_times_dt():
    """prePhysicsStep: actual += maxAcceleration x ms x 0.001 towards the target, stopping on it. With the
    DifferentialWheels default 10 rad/s^2, a wheel takes 32 steps of 32 ms (1.02 s) from 0 to 10 rad/s."""
    params = model_params(EnvConfig(robot=RobotConfig(max_acceleration=10.0)))
    speed, history = np.zeros(2), []
    for _ in range(40):
        speed = kinematics.ramp(np, speed, np.array([1.0, -0.5]), params.world, DT)
        history.append(speed.copy())
    history = np.array(history)
    np.testing.assert_allclose(history[:10, 0], 0.32 * np.arange(1, 11), rtol=1e-6)
    assert np.argmax(history[:, 0] >= 10.0) == 31 and history[-1, 0] == 10.0  # reached in step 32, then held
    np.testing.assert_allclose(history[-1, 1], -5.0)


def test_drive_geometry_is_the_2006_khepera_worlds():
    """khepera.wbt ("Author: Simon Blanchoud", "Date: 01 SEP 2006"), its DifferentialWheels node: axleLength 0.053,
    wheelRadius 0.008, maxSpeed 100 (speedUnit 0.1 rad/s in pre-6 worlds: 10 rad/s), maxAcceleration 1e+06."""
    assert (ROBOT.wheel_radius, ROBOT.axle_length) == (0.008, 0.053)
    assert (ROBOT.max_wheel_speed, ROBOT.max_acceleration) == (100 * 0.1, 1e6)
    dx, _, dtheta = kinematics.displacement(np, np.float64(0.0), np.array([10.0, 10.0]), ROBOT, DT)
    np.testing.assert_allclose(dx, 10.0 * 0.008 * DT)  # 0.08 m/s straight ahead
    _, _, spin = kinematics.displacement(np, np.float64(0.0), np.array([-10.0, 10.0]), ROBOT, DT)
    np.testing.assert_allclose(spin, 2 * 10.0 * 0.008 * DT / 0.053)  # turning on the spot about the axle's middle


def test_khepera_world_accelerates_at_once():
    """khepera.wbt sets maxAcceleration 1e+06: one 32 ms step reaches any commanded speed."""
    params = model_params(EnvConfig())
    assert ROBOT.max_acceleration == 1e6
    np.testing.assert_allclose(kinematics.ramp(np, np.zeros(2), np.array([1.0, -1.0]), params.world, DT), [10.0, -10.0])


def test_slip_noise_is_uniform_ten_percent_per_wheel():
    """noisy *= 1 - noise + U(0, 1) x noise x 2, DifferentialWheels slipNoise 0.1."""
    params = model_params(EnvConfig())
    slip = np.random.default_rng(0).uniform(-1, 1, (20000, 2))
    wheels = kinematics.slipping(np.full((20000, 2), 10.0), slip, params.world)
    assert 9.0 <= wheels.min() and wheels.max() <= 11.0
    np.testing.assert_allclose(wheels.std(0), 10.0 * 0.1 / np.sqrt(3), rtol=0.02)


def test_pose_update_is_webots_midpoint_rule():
    """delta_direction = (w1 - w0) t R / (2 L); the translation (w0 + w1) R t / 2 along angle + delta_direction;
    the angle then turns by 2 delta_direction."""
    heading, wheels = 0.3, np.array([4.0, 9.0])
    dx, dy, dtheta = kinematics.displacement(np, np.float64(heading), wheels, ROBOT, DT)
    half_turn = (9.0 - 4.0) * DT * ROBOT.wheel_radius / (2 * ROBOT.axle_length)
    advance = (4.0 + 9.0) * ROBOT.wheel_radius * DT / 2
    np.testing.assert_allclose([dx, dy, dtheta], [advance * np.cos(heading + half_turn),
                                                  advance * np.sin(heading + half_turn), 2 * half_turn])  # fmt: skip


@functools.lru_cache
def _jitted_step(static: EnvConfig):
    """env.step jitted once per static config: the tests that share one share its compile."""
    return jax.jit(functools.partial(env.step, cfg=static))


def _drive_full_speed(cfg: EnvConfig, pose, keys, **world):
    """The path (len(keys), 2) of a robot started at pose (x, y, heading) in make_world(cfg, start="CO", **world)
    and driven at full speed, one control period per key; and that world's boxes."""
    model, params = mjx.put_model(compile_model(cfg)), model_params(cfg)
    world = jax.tree.map(jnp.asarray, make_world(cfg, start="CO", **world))
    step = _jitted_step(static_part(cfg))
    state = env.reset(jax.random.key(0), model, world, params.task.success_radius, cfg)
    state, path = state._replace(data=state.data.replace(qpos=jnp.array(pose))), []
    for k in keys:
        state, _ = step(k, model, state, jnp.ones(2), params.world)
        path.append(np.asarray(env.pose(state))[:2])
    return np.array(path), arena_boxes(np, cfg.arena, np.asarray(world.obstacle_xy))


def _pressed(wall_contact: str):
    """A robot 1 mm from the north wall (inner face y = 0.5), heading 45 degrees into it, driven for 0.64 s."""
    cfg = small_env(episode_s=0.064, noise=False, wall_contact=wall_contact)
    model = mjx.put_model(compile_model(cfg))
    params = model_params(cfg)
    world = jax.tree.map(jnp.asarray, make_world(cfg, start="CO", obstacles=False))
    y = 0.5 - cfg.robot.body_radius - 1e-3
    step = _jitted_step(static_part(cfg))

    def run(command, heading=np.pi / 4, seconds=0.64):
        state = env.reset(jax.random.key(0), model, world, params.task.success_radius, cfg)
        state = state._replace(data=state.data.replace(qpos=jnp.array([0.0, y, heading])))
        for _ in range(round(seconds / cfg.sim.control_period)):
            state, encoders = step(jax.random.key(1), model, state, jnp.asarray(command), params.world)
        return np.asarray(env.pose(state)), np.asarray(encoders)

    return run, y


def test_stop_walls_keep_the_robot_where_it_hit_and_let_it_turn():
    """The Webots manual: a kinematic DifferentialWheels "will not slide on a wall"; the step's translation is
    cancelled, its rotation kept, and a blocked wheel turns no encoder."""
    run, y = _pressed("stop")
    pose, encoders = run([1.0, 1.0])
    assert abs(pose[0]) < 2e-3 and abs(pose[1] - y) < 1.5e-3  # at most the 1 mm gap closed, no sliding along x
    np.testing.assert_allclose(encoders, 0.0)
    turned, _ = run([-1.0, 1.0])  # spinning in place while touching
    assert abs(turned[2] - np.pi / 4) > 1.0 and abs(turned[0]) < 1e-6


@pytest.mark.parametrize("mode", ["slide", pytest.param("solver", marks=pytest.mark.slow)])
def test_slide_walls_let_the_robot_glide_along(mode):
    """Open-source Webots (collideKinematicRobots: pushed back out along the normal by the depth) and MuJoCo's
    frictionless contacts: the tangential part of the move is kept, and the encoders count."""
    run, y = _pressed(mode)
    pose, encoders = run([1.0, 1.0])
    glide = 0.64 * 0.075 * np.cos(np.pi / 4)  # 0.64 s at 0.075 m/s, the tangential part kept
    assert pose[0] > 0.9 * glide
    assert pose[1] < 0.5 - ROBOT.body_radius + (1e-6 if mode == "slide" else 3e-3)  # out of the wall
    assert np.all(encoders > 0.9)


@pytest.mark.parametrize("wedge_rule", [True, False], ids=["wedge rule", "Webots' averaged push alone"])
def test_slide_walls_do_not_let_the_robot_squeeze_through_a_gap_narrower_than_its_body(wedge_rule):
    """Table 7's obstacle moved 5 cm south leaves a 50 mm gap at the south wall for a 57 mm robot. Averaged,
    the wall's and the obstacle's pushes cancel and the robot squeezes through, 3.5 mm into both (robot.wedge_rule
    off); wedged between opposed pushes it stays where it was, and never goes deeper into a box than a slide step."""
    cfg = small_env(episode_s=0.064, noise=False, wall_contact="slide")
    cfg = dataclasses.replace(cfg, robot=dataclasses.replace(cfg.robot, wedge_rule=wedge_rule))
    start = [0.1, -0.5 + cfg.robot.body_radius, 0.0]  # on the south wall, heading east into the gap
    # 60 control periods, 3.8 s at full speed: 0.29 m, far enough to have passed the 0.2 m long obstacle
    path, boxes = _drive_full_speed(cfg, start, [jax.random.key(1)] * 60, obstacle_shift=(0.0, -0.05))
    if not wedge_rule:
        assert path[:, 0].max() > 0.2  # through the gap, pressed into the wall and the obstacle
        assert cfg.robot.body_radius - box_clearance(path, boxes).min() > 2e-3
        return
    assert path[:, 0].max() < 0.175  # never entered the gap (the obstacle's west face)
    assert cfg.robot.body_radius - box_clearance(path, boxes).min() < 1e-3


@pytest.mark.parametrize("heading_deg", [10.0, 45.0, 80.0])
def test_a_robot_pressing_into_a_corner_stays_within_one_step_of_its_walls(heading_deg):
    """Webots averages the two walls' pushes, so a robot driving into a corner settles inside both walls by up
    to one step's advance (slip included), and no deeper however long it pushes."""
    from mjx_khepera._src.config import step_advance_m

    cfg = small_env(episode_s=0.064, noise=True, wall_contact="slide")
    keys = jax.random.split(jax.random.key(2), 60)
    path, boxes = _drive_full_speed(cfg, [0.46, 0.46, np.radians(heading_deg)], keys, obstacles=False)
    depth = cfg.robot.body_radius - box_clearance(path, boxes).min()
    one_step = 10.0 * cfg.robot.wheel_radius * 0.032 * 1.1  # max wheel speed x radius x dt x (1 + slip)
    assert step_advance_m(cfg) == pytest.approx(one_step)
    assert 0.5e-3 < depth <= one_step


def test_a_robot_held_at_a_narrow_gap_is_pushed_into_the_wall_beside_it_by_less_than_two_steps():
    """Held by the wedge rule at the mouth of Table 7's 50 mm gap (X-0.05), 2.5 mm inside the obstacle's corner
    and touching the wall, a robot turned a little north moves off the wall; the corner's push alone (the one
    pass sees no wall contact) then sends it diagonally into the wall, deeper than a step's advance, where the
    wedge rule holds it. validity.max_penetration_steps (2) allows this; a robot going through a box would not be."""
    from mjx_khepera._src.config import ExperimentConfig, ValidityConfig, step_advance_m

    cfg = small_env(episode_s=0.064, noise=False, wall_contact="slide")
    corner, radius = np.array([0.175, -0.45]), cfg.robot.body_radius  # the shifted obstacle's south-west corner
    y = -0.5 + radius  # touching the south wall
    x = corner[0] - np.sqrt((radius - 2.5e-3) ** 2 - (corner[1] - y) ** 2)
    path, boxes = _drive_full_speed(cfg, [x, y, 0.1], [jax.random.key(1)] * 30, obstacle_shift=(0.0, -0.05))
    wall_depth = radius - (path[:, 1] + 0.5)
    advance = 10.0 * cfg.robot.wheel_radius * 0.032  # no slip here
    assert wall_depth[0] > advance and np.ptp(wall_depth) < 1e-6  # deeper than a step at once, then held
    assert radius - box_clearance(path, boxes).min() <= 2 * step_advance_m(cfg)
    assert ValidityConfig().max_penetration_steps == 2.0 and ExperimentConfig().validity == ValidityConfig()


def test_wedged_means_two_pushes_against_each_other():
    touching = np.array([True, True, False])
    corner = np.array([[0.0, -1e-3], [-2e-3, 0.0], [0.0, 1e-3]])  # perpendicular pushes (and one not touching)
    gap = np.array([[0.0, -1e-3], [0.0, 2e-3], [0.0, 0.0]])
    assert not env.wedged(np, touching, corner) and env.wedged(np, touching, gap)
    assert bool(env.wedged(jnp, jnp.asarray(touching), jnp.asarray(gap)))


def test_random_starts_keep_clear_of_obstacles_and_the_success_zone():
    """Phototaxis' random starts in Table 7's worlds (obstacles in place): a body radius plus 2 cm from every
    box, outside the lamp's success zone (a start drawn without the check can land inside an obstacle)."""
    cfg = dataclasses.replace(small_env(behaviour="phototaxis"), arena=ArenaConfig(obstacles=TWO_OBSTACLES,
                              start="random", source=("TR_CORNER",)))  # fmt: skip
    params = model_params(cfg)
    for shift in [(0.0, 0.0), (0.05, 0.0), (0.0, -0.05)]:
        world = jax.tree.map(jnp.asarray, make_world(cfg, obstacle_shift=shift))
        poses = jax.vmap(lambda k: env.random_pose(k, world, params.task.success_radius, cfg))(
            jax.random.split(jax.random.key(5), 4000)
        )
        xy = np.asarray(poses)[:, :2]
        boxes = arena_boxes(np, cfg.arena, np.asarray(world.obstacle_xy))
        assert box_clearance(xy, boxes).min() > cfg.robot.body_radius + 0.02 - 1e-6
        assert np.linalg.norm(xy - np.asarray(world.source_xy[0]), axis=-1).min() > float(params.task.success_radius)


@pytest.mark.parametrize("name", ["max_acceleration", "max_wheel_speed"])
def test_bad_drive_settings_name_the_key(name):
    from mjx_khepera._src.config import ConfigError

    with pytest.raises(ConfigError, match=f"env.robot.{name}"):
        dataclasses.replace(EnvConfig(), robot=RobotConfig(**{name: -1.0})).validate()


def test_rolling_speeds_invert_a_steps_displacement():
    """The motion reading's wheel speeds: the speeds that roll the body from one pose to the next, Webots'
    midpoint step undone, whatever the heading (across the +-pi seam too)."""
    rng = np.random.default_rng(0)
    heading, wheels = rng.uniform(-np.pi, np.pi, 64), rng.uniform(-15.0, 15.0, (64, 2))
    heading[0], wheels[0] = np.pi - 0.01, (-2.0, 2.0)  # a turn across the seam
    before = np.stack([rng.uniform(-0.4, 0.4, 64), rng.uniform(-0.4, 0.4, 64), heading], axis=-1)
    after = before + kinematics.displacement(np, heading, wheels, ROBOT, DT)
    after[:, 2] = np.arctan2(np.sin(after[:, 2]), np.cos(after[:, 2]))  # wrapped, as MuJoCo's hinge angle is not
    np.testing.assert_allclose(kinematics.rolling_speeds(np, before, after, ROBOT, DT), wheels, rtol=1e-9, atol=1e-9)
