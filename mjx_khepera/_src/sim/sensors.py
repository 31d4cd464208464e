"""The Khepera's sensors as Webots models them, written once against an array namespace `xp` (numpy or jax.numpy).

- IR proximity: one ray per sensor, cast analytically against the arena's boxes (walls and obstacles: the same
  boxes the MuJoCo model collides with), through Khepera1.proto's lookup table [0 m -> 1023, 0.05 m -> 0].
  Choice: analytic rays instead of MuJoCo rangefinders: exact for vertical-walled boxes, far cheaper in MJX
  than ray casting, and identical in numpy, so the CPU and GPU versions cannot drift. Webots' infra-red
  type divides the distance by 0.8 red + 0.2 of the surface hit (WbDistanceSensor.cpp): white walls, factor 1.
- Light: Webots' irradiance E = (ambient + I max(0, cos phi)) / (a1 + a2 d + a3 d^2) for a white lamp and the
  default white filter (WbLightSensor.cpp: per colour channel, filter-weighted sum of the three, divided by 3),
  through the table [E = 0 -> 500, E = 0.2 -> 10] (the reading falls as light rises). Occlusion off (Webots'
  default). Choice: sensors and source at the same height, so distances and angles are planar.
- RF receiver: a packet only within the emitter range; signal strength 1/r^2 (WbReceiver.cpp).
- Lookup tables (WbLookupTable.cpp): output AND noise fraction interpolated linearly between rows, held past the
  ends, then output x (1 + noise x N(0, 1)), not clipped. The N(0, 1) draws are passed in, so each backend draws
  them from its own generator (and zeros switch noise off).

Traced settings (tables, lamp, range) come in a `ModelParams`; the robot's geometry is static (`RobotConfig`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mjx_khepera._src.config import RobotConfig
from mjx_khepera._src.sim.short_axis import min_last, sum_last
from mjx_khepera._src.sim.world_params import WorldParams


def sensor_geometry(robot: RobotConfig) -> tuple[np.ndarray, np.ndarray]:
    """Body-frame sensor positions (8, 2) in m and facing angles (8,) in rad."""
    poses = np.asarray(robot.sensor_poses, dtype=np.float32)
    return poses[:, :2], np.deg2rad(poses[:, 2])


def sensor_rays(xp: Any, pose: Any, robot: RobotConfig) -> tuple[Any, Any]:
    """World-frame ray origins (..., 8, 2) and unit directions (..., 8, 2) for poses (..., 3): x, y, heading (rad).

    Every function here takes any leading batch axes (numpy batches worlds; JAX vmaps one robot)."""
    offsets, facings = sensor_geometry(robot)
    heading = pose[..., 2:3]
    cos, sin = xp.cos(heading), xp.sin(heading)
    origin_x = pose[..., 0:1] + cos * offsets[:, 0] - sin * offsets[:, 1]
    origin_y = pose[..., 1:2] + sin * offsets[:, 0] + cos * offsets[:, 1]
    angles = heading + facings
    return xp.stack([origin_x, origin_y], -1), xp.stack([xp.cos(angles), xp.sin(angles)], -1)


def ray_box_distances(xp: Any, origins: Any, directions: Any, boxes: Any, max_range: Any) -> Any:
    """Distance (m) along each ray to the nearest axis-aligned box, capped at max_range.

    origins, directions: (..., R, 2); boxes: (..., B, 4) rows (centre x, centre y, half x, half y). Slab method; a ray
    starting inside a box reads 0.
    """
    safe = xp.where(xp.abs(directions) < 1e-9, 1e-9, directions)
    inverse = 1.0 / safe[..., :, None, :]  # (..., R, 1, 2)
    centre, half, start = boxes[..., None, :, :2], boxes[..., None, :, 2:], origins[..., :, None, :]
    low = (centre - half - start) * inverse  # (..., R, B, 2)
    high = (centre + half - start) * inverse
    near, far = xp.minimum(low, high), xp.maximum(low, high)
    # Two-way max/min written out: numpy reduces a length-2 last axis far slower (the CPU version's hot spot).
    t_enter = xp.maximum(near[..., 0], near[..., 1])  # (R, B)
    t_exit = xp.minimum(far[..., 0], far[..., 1])
    hit = t_exit >= xp.maximum(t_enter, 0.0)
    distance = xp.where(hit, xp.maximum(t_enter, 0.0), np.inf)
    return xp.minimum(min_last(xp, distance), max_range)


def noisy_lookup(xp: Any, x: Any, table: Any, normal: Any) -> Any:
    """Webots lookup table (rows of input, output, noise fraction; (..., rows, 3) or (rows, 3)): output and noise
    interpolated linearly, held past the ends, then output x (1 + noise x N(0, 1)). x, normal: (..., n)."""
    value = _interp(xp, x, table[..., 0], table[..., 1])
    noise = _interp(xp, x, table[..., 0], table[..., 2])
    return value * (1.0 + noise * normal)


def _interp(xp: Any, x: Any, inputs: Any, outputs: Any) -> Any:
    """Piecewise-linear interpolation of x (..., n) through rows (..., rows), held past the ends, for any batch of
    tables (np.interp and jnp.interp take one table)."""
    x = x[..., None]  # (..., n, 1)
    lo_in, hi_in = inputs[..., None, :-1], inputs[..., None, 1:]
    lo_out, hi_out = outputs[..., None, :-1], outputs[..., None, 1:]
    t = xp.clip((x - lo_in) / (hi_in - lo_in), 0.0, 1.0)  # (..., n, rows - 1)
    # Sum the segments' increments: each contributes its share of the rise up to x (held past the ends).
    return outputs[..., None, 0] + sum_last(xp, t * (hi_out - lo_out))


def ir_readings(xp: Any, pose: Any, boxes: Any, normal: Any, robot: RobotConfig, params: WorldParams) -> Any:
    """The eight IR readings (0 far .. 1023 touching), shape (..., 8)."""
    origins, directions = sensor_rays(xp, pose, robot)
    max_range = params.ir_table[..., -1, 0][..., None]
    distance = ray_box_distances(xp, origins, directions, boxes, max_range)
    return noisy_lookup(xp, distance, params.ir_table, normal)


def irradiance(xp: Any, pose: Any, source: Any, robot: RobotConfig, params: WorldParams) -> Any:
    """Webots light-sensor irradiance at each of the eight sensors, shape (..., 8)."""
    origins, directions = sensor_rays(xp, pose, robot)
    to_light = source[..., None, :] - origins
    distance = xp.sqrt(sum_last(xp, to_light**2) + 1e-12)
    cos_phi = sum_last(xp, directions * to_light) / distance
    a = params.light_attenuation
    attenuation = 1.0 / (a[..., 0:1] + a[..., 1:2] * distance + a[..., 2:3] * distance**2)
    direct = params.light_intensity[..., None] * xp.maximum(cos_phi, 0.0)
    return (params.light_ambient[..., None] + direct) * attenuation


def light_readings(xp: Any, pose: Any, source: Any, normal: Any, robot: RobotConfig, params: WorldParams) -> Any:
    """The eight light readings (500 dark .. 10 bright), shape (..., 8)."""
    return noisy_lookup(xp, irradiance(xp, pose, source, robot, params), params.light_table, normal)


def rf_signal(xp: Any, pose: Any, source: Any, params: WorldParams) -> tuple[Any, Any]:
    """(received, strength): a packet only within rf_range; strength 1/r^2 (r = receiver-emitter distance)."""
    r_squared = sum_last(xp, (pose[..., :2] - source) ** 2)
    received = r_squared <= params.rf_range**2
    strength = 1.0 / xp.maximum(r_squared, 1e-12)
    return received, xp.where(received, strength, 0.0)
