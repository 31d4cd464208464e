"""Differential drive of the Khepera as Webots' kinematic DifferentialWheels moves it, for numpy and JAX.

WbDifferentialWheels.cpp (prePhysicsStep, kinematic mode), every basic time step dt:
1. each wheel's actual speed moves towards its target (command x max speed) by at most maxAcceleration x dt;
2. each wheel's speed is multiplied by (1 + slipNoise x U(-1, 1)), drawn per wheel and step, not fed back;
3. the heading turns by d_theta = (w_R - w_L) R dt / L and the body advances (w_L + w_R) R dt / 2 along the
   mid-step heading theta + d_theta / 2 (Webots' midpoint rule).
The move is then checked against the walls and obstacles (env.py): a blocked step keeps its turn but not its
translation ("stop"), or MuJoCo's contacts push the body out ("slide").
"""

from __future__ import annotations

from typing import Any

from mjx_khepera._src.config import EnvConfig, RobotConfig
from mjx_khepera._src.sim.world_params import WorldParams


def ramp(xp: Any, actual: Any, command: Any, params: WorldParams, dt: float) -> Any:
    """Wheel speeds (..., 2) in rad/s after one step towards command (..., 2) in [-1, 1] x max speed."""
    target = command * params.max_wheel_speed[..., None]
    limit = params.max_acceleration[..., None] * dt
    return actual + xp.clip(target - actual, -limit, limit)


def slipping(actual: Any, slip: Any, params: WorldParams) -> Any:
    """The speeds a step moves by: actual x (1 + slip_noise x slip), slip (..., 2) U(-1, 1) draws (zeros: none)."""
    return actual * (1.0 + params.slip_noise[..., None] * slip)


def displacement(xp: Any, heading: Any, wheels: Any, robot: RobotConfig, dt: float) -> Any:
    """The step's (dx, dy, d_theta) in m and rad from heading (...) and the wheels' speeds (..., 2) in rad/s."""
    left, right = wheels[..., 0], wheels[..., 1]
    turn = robot.wheel_radius * (right - left) * dt / robot.axle_length
    advance = robot.wheel_radius * (left + right) * dt / 2
    mid = heading + turn / 2
    return xp.stack([advance * xp.cos(mid), advance * xp.sin(mid), turn], axis=-1)


def wheel_move(xp: Any, heading: Any, actual: Any, command: Any, slip: Any, params: WorldParams, cfg: EnvConfig):
    """One physics step of the drive, for numpy and JAX: the wheels' actual speeds after the ramp toward `command`,
    their speeds with `slip` ((..., 2) uniforms in [-1, 1]), and the pose's move (..., 3) before any contact."""
    dt = cfg.sim.timestep
    actual = ramp(xp, actual, command, params, dt)
    wheels = slipping(actual, slip, params)
    return actual, wheels, displacement(xp, heading, wheels, cfg.robot, dt)


def rolling_speeds(xp: Any, before: Any, after: Any, robot: RobotConfig, period: float) -> Any:
    """The wheel speeds (..., 2) in rad/s that would carry the body from pose `before` to `after` (..., 3) in
    `period` s by rolling without slipping: `displacement` inverted (one midpoint step). What encoders on wheels
    that cannot spin on the floor would read: a robot held by a wall reads only the part of its move that the wall
    lets through (nothing under "stop", as the Webots manual says of a blocked kinematic robot's encoders)."""
    turn = xp.arctan2(xp.sin(after[..., 2] - before[..., 2]), xp.cos(after[..., 2] - before[..., 2]))
    mid = before[..., 2] + turn / 2
    step = after[..., :2] - before[..., :2]
    advance = step[..., 0] * xp.cos(mid) + step[..., 1] * xp.sin(mid)
    spin = turn * robot.axle_length / 2
    return xp.stack([advance - spin, advance + spin], axis=-1) / (robot.wheel_radius * period)
