"""The Khepera environment on MJX as pure functions: `reset`, `sense`, `step` (a task turns readings into the
network's inputs and a score: mjx_khepera._src.tasks).

State is explicit (`EnvState`), randomness comes from the key passed in, the static `EnvConfig` is hashable, the
traced settings come as `ModelParams` and the MJX model is a pytree argument, so every function here jits and
vmaps. Write for one robot in one world; `rollout.py` vmaps at the edge.

The drive is Webots' kinematic one (kinematics.py). At walls and obstacles (`cfg.robot.wall_contact`), MuJoCo's
collision detection (MJX's kinematics and collision stages) is run at the moved pose, then:
- "slide": the robot is pushed back out along each contact's normal by its depth, the pushes of several contacts
  averaged, heading kept: it slides along walls (open-source Webots, collideKinematicRobots); wedged between
  pushes that oppose each other, it keeps its place (`WEDGE_COSINE`);
- "stop": if the body touches any box, the step's translation is cancelled and its turn kept (the Webots manual:
  "will not slide on a wall");
- "solver": the move becomes the planar joints' velocity and `mjx.step` resolves the contacts with MuJoCo's
  frictionless constraint solver (a MuJoCo-physics reading of "slide", about 3x the cost).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import mujoco
from mujoco import mjx

from mjx_khepera._src.config import EnvConfig
from mjx_khepera._src.sim import kinematics, sensors
from mjx_khepera._src.sim.arena import World, arena_boxes, box_clearance, source_at
from mjx_khepera._src.sim.short_axis import all_last, any_last, gram, sum_last
from mjx_khepera._src.sim.world_params import WorldParams


class EnvState(NamedTuple):
    data: mjx.Data
    wheel_speed: jax.Array  # (2,) rad/s, each wheel's actual speed (after the acceleration ramp, before slip)
    step: jax.Array  # control steps taken, int32
    diverged: jax.Array  # bool: non-finite state or escaped the arena, sticky

    @property
    def pose(self) -> jax.Array:
        """(x, y, heading) of the robot, m and rad."""
        return self.data.qpos[:3]


class Readings(NamedTuple):
    ir: jax.Array  # (8,) 0 .. 1023
    light: jax.Array  # (8,) 500 .. 10
    rf_received: jax.Array  # () bool
    rf_strength: jax.Array  # () 1/r^2 where received, else 0
    source: jax.Array  # (2,) the source's position now


def pose(state: EnvState) -> jax.Array:
    """(x, y, heading) of the robot, m and rad."""
    return state.pose


def time_s(xp, steps, cfg: EnvConfig):
    """s after `steps` control steps, for numpy and JAX: the float32 clock every backend shares (the same schedule
    boundaries)."""
    return xp.asarray(steps, xp.float32) * cfg.sim.control_period


RANDOM_START_CANDIDATES = 16  # poses drawn per random start; the first `start_allowed` is taken
START_CLEARANCE_M = 0.02  # a random start's gap to every wall and obstacle, beyond the body radius


def start_allowed(xp, xy, source_xy, obstacle_xy, success_radius, cfg: EnvConfig):
    """Which candidate starts (..., K, 2) lie outside the success zone around source_xy (..., 1, 2) (a start inside
    it would be a success before any test) and clear of the obstacles at obstacle_xy (..., n, 2), for numpy and
    JAX; success_radius (..., 1)."""
    outside = xp.sum((xy - source_xy) ** 2, axis=-1) > success_radius**2
    if not cfg.arena.obstacles:
        return outside
    boxes = arena_boxes(xp, cfg.arena, obstacle_xy)[..., None, 4:, :]  # the obstacles (parked: far away)
    return outside & (box_clearance(xy, boxes, xp) > cfg.robot.body_radius + START_CLEARANCE_M)


def start_margin(cfg: EnvConfig) -> float:
    """How far from the centre a random start's x and y may be drawn: a body radius and START_CLEARANCE_M inside
    the walls."""
    return cfg.arena.half - cfg.robot.body_radius - START_CLEARANCE_M


def first_allowed(xp, xy, heading, source_xy, obstacle_xy, success_radius, cfg: EnvConfig):
    """The random start from candidates drawn uniformly, xy (..., K, 2) within `start_margin` and heading
    (..., K, 1), for numpy and JAX: the first that `start_allowed` (or the first candidate, should none be)."""
    allowed = start_allowed(xp, xy, source_xy, obstacle_xy, success_radius, cfg)
    first = xp.argmax(allowed, axis=-1)[..., None, None]
    return xp.take_along_axis(xp.concatenate([xy, heading], axis=-1), first, axis=-2)[..., 0, :]


def random_pose(key: jax.Array, world: World, success_radius: jax.Array, cfg: EnvConfig) -> jax.Array:
    """A pose uniform over the floor, START_CLEARANCE_M plus a body radius clear of the walls and obstacles, any
    heading (phototaxis, IV.A), outside the success zone of the first source: the first of the candidates drawn
    that `start_allowed`. Obstacles are avoided too: Table 7's worlds with random starts could otherwise start a
    robot inside one."""
    margin = start_margin(cfg)
    k_xy, k_heading = jax.random.split(key)
    xy = jax.random.uniform(k_xy, (RANDOM_START_CANDIDATES, 2), minval=-margin, maxval=margin)
    heading = jax.random.uniform(k_heading, (RANDOM_START_CANDIDATES, 1), minval=-jnp.pi, maxval=jnp.pi)
    return first_allowed(jnp, xy, heading, world.source_xy[0], world.obstacle_xy, success_radius, cfg)


def reset(key: jax.Array, model: mjx.Model, world: World, success_radius: jax.Array, cfg: EnvConfig) -> EnvState:
    """The robot at rest at the world's start pose, or at a random one where `world.random_start` (outside the
    task's success radius, m, of the first source)."""
    start = jnp.where(world.random_start, random_pose(key, world, success_radius, cfg), world.start_pose)
    heights = jnp.array([o.height / 2 for o in cfg.arena.obstacles]).reshape(-1, 1)
    mocap = jnp.concatenate([world.obstacle_xy, heights], axis=-1)
    data = mjx.make_data(model).replace(qpos=start, mocap_pos=mocap)
    return EnvState(data=data, wheel_speed=jnp.zeros(2), step=jnp.int32(0), diverged=jnp.array(False))


class SenseNoise(NamedTuple):
    """The standard normals of one reading's lookup-table noise (zeros when cfg.sim.noise is off)."""

    ir: jax.Array  # (8,)
    light: jax.Array  # (8,)


def sense_noise(key: jax.Array, cfg: EnvConfig) -> SenseNoise:
    """The noise `sense(key, ...)` reads with: a function of the key alone, so it can be drawn ahead."""
    with jax.named_scope("noise"):
        k_ir, k_light = jax.random.split(key)
        noise = (lambda k: jax.random.normal(k, (8,))) if cfg.sim.noise else (lambda k: jnp.zeros(8))
        return SenseNoise(noise(k_ir), noise(k_light))


def sense(key: jax.Array, state: EnvState, world: World, params: WorldParams, cfg: EnvConfig) -> Readings:
    """All sensor readings now, with Webots' lookup-table noise when cfg.sim.noise."""
    return sense_with(sense_noise(key, cfg), state, world, params, cfg)


def sense_with(noise: SenseNoise, state: EnvState, world: World, params: WorldParams, cfg: EnvConfig) -> Readings:
    """`sense` with its noise drawn already (`sense_noise`)."""
    source = source_at(world.source_xy, time_s(jnp, state.step, cfg), cfg.arena.source_period_s, jnp)
    boxes = arena_boxes(jnp, cfg.arena, world.obstacle_xy)
    return readings(jnp, pose(state), source, boxes, noise.ir, noise.light, params, cfg)


def readings(xp, pose, source, boxes, ir_noise, light_noise, params: WorldParams, cfg: EnvConfig) -> Readings:
    """Every sensor at `pose` (..., 3), the source at `source` (..., 2), the IR rays against `boxes`, for numpy and
    JAX: the one place a reading is made (the CPU version draws its noise, (..., 8) normals each, its own way)."""
    received, strength = sensors.rf_signal(xp, pose, source, params)
    return Readings(
        ir=sensors.ir_readings(xp, pose, boxes, ir_noise, cfg.robot, params),
        light=sensors.light_readings(xp, pose, source, light_noise, cfg.robot, params),
        rf_received=received,
        rf_strength=strength,
        source=source,
    )


ROBOT_GEOM = "collision_proxy"  # the robot's collision geom in arena.mjcf


def contacts(model: mjx.Model, data: mjx.Data, qpos: jax.Array):
    """MuJoCo's contacts of the robot at `qpos`: (penetrating (C,) bool, push (C, 2) m that moves the robot out
    of each along its normal)."""
    with jax.named_scope("collision"):
        # mujoco-mjx 4.1.0's Data holds the contacts under `_impl` only (its JAX implementation's fields); there is no
        # public field. The version is pinned (constraints.txt), and the sim tests would fail should it move.
        contact = mjx.collision(model, mjx.kinematics(model, data.replace(qpos=qpos)))._impl.contact
    robot = mjx.name2id(model, mujoco.mjtObj.mjOBJ_GEOM, ROBOT_GEOM)
    side = jnp.where(contact.geom[:, 0] == robot, -1.0, 1.0)  # the normal points from geom 1 to geom 2
    return contact.dist < 0.0, (side * -contact.dist)[:, None] * contact.frame[:, 0, :2]


def resolve(
    model: mjx.Model, data: mjx.Data, moved: jax.Array, mode: str, wedge_rule: jax.Array
) -> tuple[jax.Array, jax.Array]:
    """The pose after a kinematic move to `moved` (3,) against the walls, and whether the move was blocked;
    wedge_rule () bool: a wedged robot keeps its place (`wedged`)."""
    touching, push = contacts(model, data, moved)
    blocked = any_last(jnp, touching)
    held = jnp.concatenate([data.qpos[:2], moved[2:]])  # the turn kept, the translation lost
    if mode == "stop":
        return jnp.where(blocked, held, moved), blocked
    count = jnp.maximum(sum_last(jnp, touching.astype(jnp.int32)), 1)
    mean_push = sum_last(jnp, jnp.where(touching[:, None], push, 0.0).T) / count  # Webots averages the pushes
    slid = jnp.concatenate([moved[:2] + mean_push, moved[2:]])
    stuck = wedged(jnp, touching, push) & wedge_rule
    return jnp.where(stuck, held, slid), jnp.array(False)


# Choice: pushes that point against each other (cosine below this) mean a gap narrower than the body. Averaged,
# they cancel and the robot squeezes through: 3.5 mm into both sides of the 50 mm gap that Table 7's shifted
# obstacle leaves at the south wall (measured in the RF family study, results/README.md; pinned
# by tests/sim/test_kinematics.py). Such a step keeps its turn and loses its translation, as "stop" does.
# Corners (perpendicular pushes) still slide.
WEDGE_COSINE = -0.1


def wedged(xp, touching, push):
    """Whether any two touching contacts (C,) push (C, 2) against each other, for numpy and JAX."""
    unit = push / xp.maximum(xp.sqrt(sum_last(xp, push**2))[..., None], 1e-12)
    opposed = (gram(xp, unit) < WEDGE_COSINE) & touching[:, None] & touching[None, :]
    return any_last(xp, any_last(xp, opposed))


def slip_noise(key: jax.Array, cfg: EnvConfig) -> jax.Array:
    """(substeps, 2) uniforms in [-1, 1], each physics step's slip noise (zeros when cfg.sim.noise is off): the
    noise `step(key, ...)` drives with, a function of the key alone, so it can be drawn ahead."""
    with jax.named_scope("noise"):
        keys = jax.random.split(key, cfg.sim.substeps)
        uniform = lambda k: jax.random.uniform(k, (2,), minval=-1.0, maxval=1.0)  # noqa: E731
        return jax.vmap(uniform)(keys) if cfg.sim.noise else jnp.zeros((cfg.sim.substeps, 2))


def step(
    key: jax.Array, model: mjx.Model, state: EnvState, command: jax.Array, params: WorldParams, cfg: EnvConfig
) -> tuple[EnvState, jax.Array]:
    """Hold the wheel command (2,) in [-1, 1] for one control period of cfg.sim.substeps physics steps, each with
    its own ramp step and slip noise. Returns the new state and the encoders' mean wheel speeds (2,) over the
    period, as a fraction of the maximum speed (a blocked "stop" step turns no encoder: the Webots manual; a
    sliding robot's encoders count, as in open-source Webots)."""
    return step_with(slip_noise(key, cfg), model, state, command, params, cfg)


def step_with(
    slip: jax.Array, model: mjx.Model, state: EnvState, command: jax.Array, params: WorldParams, cfg: EnvConfig
) -> tuple[EnvState, jax.Array]:
    """`step` with its slip noise (substeps, 2) drawn already (`slip_noise`)."""
    dt = cfg.sim.timestep

    def physics(carry: tuple[mjx.Data, jax.Array], slip: jax.Array):
        data, actual = carry
        actual, wheels, move = kinematics.wheel_move(jnp, data.qpos[2], actual, command, slip, params, cfg)
        if cfg.robot.wall_contact == "solver":
            return (mjx.step(model, data.replace(qvel=move / dt)), actual), wheels
        qpos, blocked = resolve(model, data, data.qpos + move, cfg.robot.wall_contact, params.wedge_rule)
        return (data.replace(qpos=qpos), actual), jnp.where(blocked, 0.0, wheels)

    # Unrolled (up to 8 substeps): a nested loop costs a round trip per control step where the GPU is latency
    # bound (benchmarks/NOTES.md); the results are the same.
    carry = (state.data, state.wheel_speed)
    (data, actual), wheels = jax.lax.scan(physics, carry, slip, unroll=min(cfg.sim.substeps, 8))
    encoders = jnp.mean(wheels, axis=0) / params.max_wheel_speed
    diverged = state.diverged | escaped(jnp, data.qpos, data.qvel, cfg)
    return EnvState(data=data, wheel_speed=actual, step=state.step + 1, diverged=diverged), encoders


def escaped(xp, qpos, qvel, cfg: EnvConfig):
    """A diverged world, for numpy and JAX (qpos, qvel (..., 3)): non-finite state, or the robot's centre more than
    a body radius past a wall."""
    finite = all_last(xp, xp.isfinite(qpos)) & all_last(xp, xp.isfinite(qvel))
    outside = any_last(xp, xp.abs(qpos[..., :2]) > cfg.arena.half)
    return ~finite | outside
