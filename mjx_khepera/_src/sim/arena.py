"""The walled 1 m x 1 m arena of the paper (Section IV) as a MuJoCo model, and the batched world variants.

One compiled model serves every variant. What changes between worlds (start pose, obstacle placement, source
position and its schedule) is a `World` pytree of arrays: obstacles are mocap bodies whose positions live in the
simulation state, sources are points seen only by the analytic sensors, so batching worlds never recompiles.

The robot is planar (slide x, slide y, hinge yaw), driven kinematically (see kinematics.py). Its collision proxy is
a sphere of the body's radius: MJX has no cylinder-box collision (MJX's feature list); the cylinder is kept for
looks only. Walls and obstacles collide with the robot and not with each other (contype 2 / conaffinity 1 against
the robot's 1 / 2). Choice: frictionless contacts (condim 1): a robot pushing a wall at an angle slides along it,
as a kinematic Webots robot did, and the solver has one row per contact.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import mujoco
import numpy as np
from mujoco import mjx

from mjx_khepera._src.config import ArenaConfig, EnvConfig, is_static_part, static_part
from mjx_khepera._src.sim.short_axis import select_row

FAR_AWAY = 10.0  # m: where an absent obstacle is parked, beyond every sensor and contact


class World(NamedTuple):
    """One world variant (add leading axes for a batch).

    start_pose: (3,) x, y (m), heading (rad); ignored where random_start.
    random_start: () bool, draw the start pose uniformly at reset (the phototaxis evolution setup).
    obstacle_xy: (num_obstacles, 2) obstacle centres (m).
    source_xy: (num_segments, 2) the source's position in each period of the schedule (m).
    """

    start_pose: np.ndarray
    random_start: np.ndarray
    obstacle_xy: np.ndarray
    source_xy: np.ndarray


def wall_boxes(arena: ArenaConfig) -> np.ndarray:
    """The four walls as (centre x, centre y, half x, half y) rows, inner faces at +-size/2."""
    h, t = arena.half, arena.wall_thickness / 2
    return np.array(
        [[0, h + t, h + 2 * t, t], [0, -h - t, h + 2 * t, t], [h + t, 0, t, h], [-h - t, 0, t, h]],
        dtype=np.float32,
    )


def obstacle_half_sizes(arena: ArenaConfig) -> np.ndarray:
    """(num_obstacles, 2) obstacle half sizes (m)."""
    return np.array([o.half_size for o in arena.obstacles], dtype=np.float32).reshape(-1, 2)


def mjcf(cfg: EnvConfig) -> str:
    """The arena and robot as MJCF text."""
    arena, robot, sim = cfg.arena, cfg.robot, cfg.sim
    walls = "\n".join(
        f'    <geom name="wall_{i}" type="box" pos="{x} {y} {arena.wall_height / 2}" '
        f'size="{hx} {hy} {arena.wall_height / 2}" material="wall" contype="2" conaffinity="1"/>'
        for i, (x, y, hx, hy) in enumerate(wall_boxes(arena).tolist())
    )
    obstacles = "\n".join(
        f'    <body name="obstacle_{i}" mocap="true" pos="{o.center[0]} {o.center[1]} {o.height / 2}">\n'
        f'      <geom type="box" size="{o.half_size[0]} {o.half_size[1]} {o.height / 2}" material="obstacle" '
        f'contype="2" conaffinity="1"/>\n    </body>'
        for i, o in enumerate(arena.obstacles)
    )
    z = robot.body_height / 2 + 0.002  # body centre 0.012 m above ground (Khepera1.proto)
    return f"""<mujoco model="khepera_arena">
  <option timestep="{sim.timestep}" gravity="0 0 0" solver="Newton" iterations="{sim.solver_iterations}"
          ls_iterations="{sim.solver_ls_iterations}" integrator="Euler">
    <flag eulerdamp="disable"/>
  </option>
  <asset>
    <material name="floor" rgba="0.85 0.85 0.8 1"/>
    <material name="wall" rgba="0.55 0.45 0.35 1"/>
    <material name="obstacle" rgba="0.2 0.35 0.8 1"/>
    <material name="robot" rgba="0.1 0.6 0.2 1"/>
  </asset>
  <default><geom condim="1" contype="0" conaffinity="0"/></default>
  <worldbody>
    <light pos="0 0 2" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="{arena.half} {arena.half} 0.01" material="floor"/>
{walls}
{obstacles}
    <body name="robot" pos="0 0 {z}">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <geom name="collision_proxy" type="sphere" size="{robot.body_radius}" mass="{robot.body_mass}"
            contype="1" conaffinity="2" rgba="0 0 0 0"/>
      <geom name="body" type="cylinder" size="{robot.body_radius} {robot.body_height / 2}" mass="0"
            material="robot"/>
      <geom name="nose" type="box" pos="{robot.body_radius * 0.7} 0 {robot.body_height / 2}"
            size="0.006 0.004 0.002" mass="0" rgba="1 1 1 1"/>
    </body>
  </worldbody>
</mujoco>
"""


def compile_model(cfg: EnvConfig) -> mujoco.MjModel:
    """The C MuJoCo model of the arena. It depends on the config's static part only (a full config is
    validated first; a `config.static_part` is taken as it is)."""
    if not is_static_part(cfg):
        cfg.validate()
    return mujoco.MjModel.from_xml_string(mjcf(cfg))


def pose_of(arena: ArenaConfig, name: str) -> np.ndarray:
    x, y, heading_deg = arena.start_poses[name]
    return np.array([x, y, np.deg2rad(heading_deg)], dtype=np.float32)


def make_world(
    cfg: EnvConfig,
    start: str | None = None,
    obstacle_shift: tuple[float, float] = (0.0, 0.0),
    source: tuple[str, ...] | None = None,
    obstacles: bool = True,
) -> World:
    """A world from the config: named start (or "random"), both obstacles shifted by obstacle_shift (m),
    source schedule by spot names; obstacles=False parks them far away (same compiled model)."""
    arena = cfg.arena
    start = arena.start if start is None else start
    names = arena.source if source is None else source
    if start != "random" and start not in arena.start_poses:
        raise ValueError(f"start {start!r} is not one of {sorted(arena.start_poses)} or 'random'")
    unknown = [n for n in names if n not in arena.source_spots]
    if unknown:
        raise ValueError(f"source spot(s) {unknown} not among {sorted(arena.source_spots)}")
    centres = np.array([o.center for o in arena.obstacles], dtype=np.float32).reshape(-1, 2)
    centres = centres + np.asarray(obstacle_shift, np.float32) if obstacles else centres * 0 + FAR_AWAY
    return World(
        start_pose=np.zeros(3, np.float32) if start == "random" else pose_of(arena, start),
        random_start=np.array(start == "random"),
        obstacle_xy=centres,
        source_xy=np.array([arena.source_spots[n] for n in names], dtype=np.float32),
    )


def stack_worlds(worlds: list[World]) -> World:
    """Stack worlds of equal shapes on a new leading axis."""
    return World(*(np.stack(parts) for parts in zip(*worlds)))


def schedule_index(time, period_s: float, num_segments: int, xp=np):
    """Which period of the source schedule `time` (s) falls in; the last one is held after the schedule ends."""
    return xp.minimum((time // period_s).astype(np.int32), num_segments - 1)


def source_at(world_source_xy, time, period_s: float, xp=np):
    """The source position (..., 2) at `time` (s, one clock for the batch) from schedules (..., S, 2)."""
    return select_row(xp, world_source_xy, schedule_index(time, period_s, world_source_xy.shape[-2], xp))


def arena_boxes(xp, arena: ArenaConfig, obstacle_xy):
    """All boxes the IR rays see: the walls, then the obstacles at this world's positions, (4 + n, 4)."""
    batch = obstacle_xy.shape[:-2]
    walls = xp.broadcast_to(xp.asarray(wall_boxes(arena)), batch + (4, 4))
    halves = xp.broadcast_to(xp.asarray(obstacle_half_sizes(arena)), obstacle_xy.shape)
    obstacles = xp.concatenate([obstacle_xy, halves], axis=-1).astype(walls.dtype)
    return xp.concatenate([walls, obstacles], axis=-2)


def box_distances(points, boxes, xp=np):
    """Distance (m) from each point (..., 2) to each box's surface (..., B), 0 inside; boxes (..., B, 4) as in
    `arena_boxes`, broadcast against the points' leading axes."""
    gap = xp.maximum(xp.abs(points[..., None, :] - boxes[..., :2]) - boxes[..., 2:], 0.0)
    return xp.sqrt((gap**2).sum(-1))


def box_clearance(points, boxes, xp=np):
    """Distance (m) from each point (..., 2) to the nearest box surface, 0 inside (`box_distances`)."""
    return box_distances(points, boxes, xp).min(-1)


def path_clearance(points, obstacle_xy, arena: ArenaConfig):
    """Distance (m) from robot centres (..., T, 2) to the nearest wall or obstacle surface of their world; the
    obstacles (..., n, 2) of each world, their leading axes broadcast against the points' but T."""
    return box_clearance(points, arena_boxes(np, arena, obstacle_xy)[..., None, :, :])


def deepest_penetration(clearance, body_radius: float) -> float:
    """m: the deepest the body (a disc of body_radius) went into a wall or obstacle, from its centre's clearances;
    0 where it never touched one (or there is no clearance)."""
    return float(max(0.0, body_radius - clearance.min())) if clearance.size else 0.0


def mjx_model(cfg: EnvConfig) -> mjx.Model:
    """The MJX model of an arena config, built once per static part in a process."""
    return _mjx_model(static_part(cfg))


@functools.lru_cache(maxsize=8)
def _mjx_model(static: EnvConfig) -> mjx.Model:
    return mjx.put_model(compile_model(static))
