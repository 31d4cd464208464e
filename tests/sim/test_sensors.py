"""Sensor readings against hand-computed cases and Webots' sources, and the analytic IR rays against MuJoCo's own
ray caster."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from mjx_khepera._src.config import EnvConfig, RobotConfig, SensorConfig
from mjx_khepera._src.sim import sensors
from mjx_khepera._src.sim.arena import FAR_AWAY, arena_boxes, compile_model
from mjx_khepera._src.sim.world_params import WorldParams
from tests.conftest import small_env

ROBOT, SENSORS = RobotConfig(), SensorConfig()
PARAMS = WorldParams.from_config(EnvConfig())
NO_NOISE = np.zeros(8, np.float32)
FRONT = (2, 3)  # the two sensors facing straight ahead (Khepera1.proto)


def front_sensor_distance_pose(gap: float) -> np.ndarray:
    """A pose facing north whose front sensors sit `gap` metres from the north wall (inner face y = 0.5)."""
    sensor_x = ROBOT.sensor_poses[2][0]
    return np.array([0.0, 0.5 - gap - sensor_x, np.pi / 2], np.float32)


@pytest.mark.parametrize("xp", [np, jnp])
def test_wall_2_5_cm_ahead_reads_the_lookup_table(xp):
    boxes = arena_boxes(xp, small_env().arena, xp.full((2, 2), FAR_AWAY, dtype=xp.float32))
    ir = np.asarray(
        sensors.ir_readings(xp, xp.asarray(front_sensor_distance_pose(0.025)), boxes, NO_NOISE, ROBOT, PARAMS)
    )
    # Table [0 m -> 1023, 0.05 m -> 0]: halfway reads 511.5; the side and back sensors see nothing (0).
    np.testing.assert_allclose(ir[list(FRONT)], 511.5, rtol=1e-4)
    assert np.all(ir[[5, 6, 7]] == 0.0)


def test_ir_beyond_range_reads_zero_and_touching_reads_max():
    boxes = arena_boxes(np, small_env().arena, np.full((2, 2), FAR_AWAY, np.float32))
    far = sensors.ir_readings(np, front_sensor_distance_pose(0.06), boxes, NO_NOISE, ROBOT, PARAMS)
    near = sensors.ir_readings(np, front_sensor_distance_pose(0.0), boxes, NO_NOISE, ROBOT, PARAMS)
    assert np.all(far == 0.0)
    np.testing.assert_allclose(near[list(FRONT)], 1023.0, rtol=1e-4)


def test_analytic_rays_match_mujoco_ray_casting():
    """The rays see exactly the boxes MuJoCo collides with: compare with mj_ray on the compiled model."""
    cfg = small_env()
    model = compile_model(cfg)
    data = mujoco.MjData(model)
    data.mocap_pos[:, :2] = [o.center for o in cfg.arena.obstacles]
    mujoco.mj_forward(model, data)
    robot_body = model.body("robot").id
    rng = np.random.default_rng(0)
    boxes = arena_boxes(np, cfg.arena, np.array([o.center for o in cfg.arena.obstacles], np.float32))
    geom_id = np.zeros(1, np.int32)
    for _ in range(200):
        pose = np.array([*rng.uniform(-0.48, 0.48, 2), rng.uniform(-np.pi, np.pi)], np.float32)
        origins, directions = sensors.sensor_rays(np, pose, ROBOT)
        ours = sensors.ray_box_distances(np, origins, directions, boxes, max_range=2.0)
        for o, d, mine in zip(origins, directions, ours):
            z = 0.012
            theirs = mujoco.mj_ray(model, data, [o[0], o[1], z], [d[0], d[1], 0.0], None, 1, robot_body, geom_id)
            if mine == 0.0:  # the ray starts inside a box; MuJoCo reports the exit or nothing
                continue
            theirs = 2.0 if theirs < 0 else min(theirs, 2.0)
            assert abs(mine - theirs) < 1e-4, (pose, mine, theirs)


def test_light_ahead_is_brighter_than_behind():
    pose = np.array([0.0, 0.0, 0.0], np.float32)  # facing +x
    ahead = sensors.light_readings(np, pose, np.array([0.3, 0.0], np.float32), NO_NOISE, ROBOT, PARAMS)
    behind = sensors.light_readings(np, pose, np.array([-0.3, 0.0], np.float32), NO_NOISE, ROBOT, PARAMS)
    assert ahead[list(FRONT)].max() < behind[list(FRONT)].min()  # lower reading = brighter
    assert behind[[6, 7]].max() < ahead[[6, 7]].min()
    # Facing away from the light: no direct irradiance, so the front sensors read the dark value.
    np.testing.assert_allclose(behind[list(FRONT)], SENSORS.light_dark_value)


def test_light_irradiance_follows_inverse_square():
    pose = np.array([0.0, 0.0, 0.0], np.float32)
    e = [sensors.irradiance(np, pose, np.array([d, 0.0], np.float32), ROBOT, PARAMS)[2] for d in (0.4, 0.8)]
    # Front sensor is 0.027 m ahead of the centre: distances 0.373 and 0.773.
    np.testing.assert_allclose(e[0] / e[1], (0.773 / 0.373) ** 2, rtol=1e-3)


def test_rf_signal_inside_and_outside_range():
    source = np.array([0.0, 0.0], np.float32)
    for r in (0.05, 0.2, 0.299):
        received, strength = sensors.rf_signal(np, np.array([r, 0.0, 0.0], np.float32), source, PARAMS)
        assert received
        np.testing.assert_allclose(strength, 1.0 / r**2, rtol=1e-4)
    for r in (0.301, 0.5):
        received, strength = sensors.rf_signal(np, np.array([0.0, r, 1.0], np.float32), source, PARAMS)
        assert not received and strength == 0.0


def test_lookup_noise_is_relative_gaussian():
    """IR table [0 m -> 1023 (noise 0), 0.05 m -> 0 (noise 0.01)]: at 2.5 cm the value is 511.5 and the noise
    fraction is interpolated too, 0.005, so the reading's standard deviation is 511.5 x 0.005 = 2.56."""
    normal = np.asarray(jax.random.normal(jax.random.key(3), (20000,)))
    x = np.full(20000, 0.025, np.float32)
    value = sensors.noisy_lookup(np, x, np.asarray(SENSORS.ir_table, np.float32), normal)
    assert abs(value.mean() - 511.5) < 0.1
    np.testing.assert_allclose(value.std(), 511.5 * 0.005, rtol=0.03)


# --------------------------------------------------------------- Webots parity: each figure pinned to its source


def test_tables_are_khepera_wbt():
    """khepera.wbt (Blanchoud 2006) / Khepera1.proto: DistanceSensor lookupTable [0 1023 0, 0.05 0 0.01], LightSensor
    lookupTable [0 500 0.1, 0.2 10 0.1]."""
    assert SENSORS.ir_table == ((0.0, 1023.0, 0.0), (0.05, 0.0, 0.01))
    assert SENSORS.light_table == ((0.0, 500.0, 0.1), (0.2, 10.0, 0.1))


def test_touching_ir_sensor_reads_exactly_1023_whatever_the_noise():
    """WbLookupTable.cpp interpolates the noise column: at 0 m it is 0, so no draw moves the reading."""
    boxes = arena_boxes(np, small_env().arena, np.full((2, 2), FAR_AWAY, np.float32))
    big_noise = np.full(8, 3.0, np.float32)
    near = sensors.ir_readings(np, front_sensor_distance_pose(0.0), boxes, big_noise, ROBOT, PARAMS)
    np.testing.assert_allclose(near[list(FRONT)], 1023.0, rtol=1e-6)


def test_irradiance_is_webots_white_lamp_formula():
    """WbLightSensor.cpp: per channel att x (ambient + I cos phi) x colour, the filter-weighted sum of the three
    channels divided by 3; for a white lamp and filter that is att x (ambient + I cos phi), with no further 1/3."""
    pose = np.array([0.0, 0.0, 0.0], np.float32)  # facing +x; sensor 2 sits at (0.027, 0.0075) facing +x
    lamp = np.array([0.5, 0.0075], np.float32)
    params = PARAMS._replace(light_intensity=np.float32(0.7), light_ambient=np.float32(0.05),
                             light_attenuation=np.array([0.5, 0.0, 2.0], np.float32))  # fmt: skip
    d = 0.5 - 0.027
    expected = (0.05 + 0.7 * 1.0) / (0.5 + 2.0 * d**2)
    np.testing.assert_allclose(sensors.irradiance(np, pose, lamp, ROBOT, params)[2], expected, rtol=1e-5)


def test_light_table_saturates_and_noise_is_ten_percent():
    """E >= 0.2 reads 10 (held past the table's end); noise 0.1 of the value in both rows."""
    table = np.asarray(SENSORS.light_table, np.float32)
    bright = sensors.noisy_lookup(np, np.array([0.2, 5.0], np.float32), table, np.zeros(2, np.float32))
    np.testing.assert_allclose(bright, 10.0)
    noisy = sensors.noisy_lookup(np, np.array([0.0], np.float32), table, np.array([1.0], np.float32))
    np.testing.assert_allclose(noisy, 550.0)


def test_lookup_interpolates_any_batch_of_tables():
    """Three-row tables, batched: the same as np.interp row by row."""
    rng = np.random.default_rng(0)
    tables = np.stack([np.stack([np.cumsum(rng.uniform(0.1, 1, 3)), rng.uniform(0, 9, 3), np.zeros(3)], -1)
                       for _ in range(4)]).astype(np.float32)  # fmt: skip
    x = rng.uniform(-1, 4, (4, 6)).astype(np.float32)
    ours = sensors.noisy_lookup(np, x, tables, np.zeros_like(x))
    expected = np.stack([np.interp(x[i], tables[i, :, 0], tables[i, :, 1]) for i in range(4)])
    np.testing.assert_allclose(ours, expected, rtol=1e-5, atol=1e-5)
