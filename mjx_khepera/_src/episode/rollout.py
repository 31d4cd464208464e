"""Episodes on MJX: a fixed-length `lax.scan` of network -> `step.transition` (drive, score, sense), vmapped over
any batch of (genome, world).

`rollout` runs one genome in one world under one `ModelParams`; `evaluate` runs a whole batch (population x
repeats x trials x worlds, any leading shape, each episode with its own params) in one jitted call, compiled
for the config's static part only. The scan carries sums, not histories (`step.Sums`: the episode's fitness
terms, the first time the robot reached the source in each period of the source schedule, the time spent there),
and the State, whose divergence flag is sticky. A trajectory is recorded only when asked, every `record_every`
control steps.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding
from jax.sharding import PartitionSpec as P
from mujoco import mjx

from mjx_khepera._src.config import EnvConfig, is_static_part, static_part
from mjx_khepera._src.episode import step
from mjx_khepera._src.episode.model_params import ModelParams, broadcast_params, model_params
from mjx_khepera._src.episode.step import EpisodeStats, State, Sums
from mjx_khepera._src.sim import env
from mjx_khepera._src.sim.arena import World
from pde.genome import MaskedNetwork


class _Carry(NamedTuple):
    state: State
    key: jax.Array  # the episode's key chain
    drive_key: jax.Array  # the coming step's slip noise (split with the sense key of `state`)
    sums: Sums


class StepRecord(NamedTuple):
    """What one control step sensed and did (episode/trace.py stacks them; the rollout keeps only sums)."""

    time_s: jax.Array  # () s, when the readings were taken
    pose: jax.Array  # (3,) x, y (m), heading (rad) then
    readings: env.Readings
    observation: jax.Array  # (num_inputs,) the network's inputs
    command: jax.Array  # (2,) wheel commands in [-1, 1]
    encoders: jax.Array  # (2,) the wheels' measured speeds over the period, fraction of the maximum


def reset(k_reset: jax.Array, k_sense: jax.Array, model: mjx.Model, world: World, params: ModelParams, cfg: EnvConfig):
    """The `State` at the world's start, sensed with `k_sense`'s noise."""
    physics = env.reset(k_reset, model, world, params.task.success_radius, cfg)
    return step.observed(jnp, physics, world, env.sense(k_sense, physics, world, params.world, cfg), params, cfg)


class StepNoise(NamedTuple):
    """One control step's noise: the drive's slip (substeps, 2) and the readings' after it (`env.SenseNoise`)."""

    slip: jax.Array
    sense: env.SenseNoise


def step_noise(k_drive: jax.Array, k_sense: jax.Array, cfg: EnvConfig) -> StepNoise:
    return StepNoise(env.slip_noise(k_drive, cfg), env.sense_noise(k_sense, cfg))


def transition(
    k_drive: jax.Array, k_sense: jax.Array, model: mjx.Model, state: State, action, params: ModelParams, cfg: EnvConfig
) -> State:
    """`step.transition` on MJX: the drive's slip noise from `k_drive`, the new readings' noise from `k_sense`."""
    return transition_with(step_noise(k_drive, k_sense, cfg), model, state, action, params, cfg)


def backend(noise: StepNoise, model: mjx.Model, world: World, params: ModelParams, cfg: EnvConfig):
    """MJX's `drive` and `sense` for `step.transition`, with one control step's noise drawn already."""

    def drive(physics, command):
        with jax.named_scope("drive"):
            return env.step_with(noise.slip, model, physics, command, params.world, cfg)

    def sense(physics):
        with jax.named_scope("sense"):
            return env.sense_with(noise.sense, physics, world, params.world, cfg)

    return drive, sense


def transition_with(noise: StepNoise, model: mjx.Model, state: State, action, params: ModelParams, cfg: EnvConfig):
    """`transition` with its noise drawn already."""
    return step.transition(jnp, *backend(noise, model, state.world, params, cfg), state, action, params, cfg)


def noisy_step(
    carry: _Carry, noise: StepNoise, genome: MaskedNetwork, params: ModelParams, model: mjx.Model, cfg: EnvConfig
) -> tuple[_Carry, StepRecord]:
    """`step.episode_step` on MJX with `noise`, the carry's keys untouched; and what the step sensed and did."""
    before, (drive, sense) = carry.state, backend(noise, model, carry.state.world, params, cfg)
    after, sums, command = step.episode_step(jnp, drive, sense, before, carry.sums, genome, params, cfg)
    time = env.time_s(jnp, before.physics.step, cfg)
    record = StepRecord(time, before.physics.pose, before.readings, before.obs, command, after.metrics.encoders)
    return carry._replace(state=after, sums=sums), record


def control_step(
    carry: _Carry, genome: MaskedNetwork, params: ModelParams, model: mjx.Model, cfg: EnvConfig
) -> tuple[_Carry, StepRecord]:
    """One control step (`noisy_step`), its noise drawn from the carry's key chain."""
    with jax.named_scope("keys"):
        key, k_sense, k_drive = jax.random.split(carry.key, 3)
        noise = step_noise(carry.drive_key, k_sense, cfg)
    return noisy_step(carry._replace(key=key, drive_key=k_drive), noise, genome, params, model, cfg)


def block_noise(carry: _Carry, size: int, cfg: EnvConfig) -> tuple[_Carry, StepNoise]:
    """The noise of the carry's next `size` control steps, (size, ...) leaves, and the carry's key chain `size`
    links on: the draws `control_step` would make, one step after another, made together (the chain's links are
    sequential, the draws from them are not)."""
    with jax.named_scope("keys"):
        key, drive_key, links = carry.key, carry.drive_key, []
        for _ in range(size):
            key, k_sense, k_drive = jax.random.split(key, 3)
            links.append((drive_key, k_sense))
            drive_key = k_drive
        drive_keys, sense_keys = (jnp.stack(k) for k in zip(*links))
    noise = jax.vmap(step_noise, (0, 0, None))(drive_keys, sense_keys, cfg)
    return carry._replace(key=key, drive_key=drive_key), noise


def noise_block(sim) -> int:
    """The control steps whose noise `block_noise` draws at once: the largest divisor of the episode's length up to
    `sim.noise_block`. The episode's loop runs over blocks of that many steps, each block's draws made together
    before its steps. Why: drawn inside the step, each link of the key chain and each draw from it is a kernel of
    its own every control step; drawn a block ahead, they are a few kernels a block (benchmarks/NOTES.md)."""
    steps = sim.num_control_steps
    return max(d for d in range(1, min(sim.noise_block, steps) + 1) if steps % d == 0)


def start(key: jax.Array, model: mjx.Model, world: World, params: ModelParams, cfg: EnvConfig) -> _Carry:
    """An episode's first carry: the reset state and empty sums. Its keys: the reset's, then a chain split three
    ways a step (the next link, the sensing after the step, the slip noise of the step after)."""
    k_reset, k_run = jax.random.split(key)
    key, k_sense, k_drive = jax.random.split(k_run, 3)
    state = reset(k_reset, k_sense, model, world, params, cfg)
    return _Carry(state, key, k_drive, step.no_sums(jnp, state))


def rollout(
    key: jax.Array,
    model: mjx.Model,
    genome: MaskedNetwork,
    world: World,
    params: ModelParams,
    cfg: EnvConfig,
    record_every: int = 0,
) -> tuple[EpisodeStats, jax.Array | None]:
    """One episode of cfg.sim.episode_s seconds. Returns its stats and, if record_every > 0, the start pose and
    the pose after every record_every control steps, (1 + num_steps // record_every, 3) (else None)."""
    world, params = jax.tree.map(jnp.asarray, (world, params))
    first = start(key, model, world, params, cfg)
    body = functools.partial(noisy_step, genome=genome, params=params, model=model, cfg=cfg)
    num_steps, unroll, size = cfg.sim.num_control_steps, cfg.sim.scan_unroll, noise_block(cfg.sim)

    def one_step(c: _Carry, noise: StepNoise) -> tuple[_Carry, jax.Array | None]:
        c, _ = body(c, noise)
        return c, (c.state.physics.pose if record_every > 0 else None)

    def block(c: _Carry, _) -> tuple[_Carry, jax.Array | None]:
        c, noise = block_noise(c, size, cfg)
        return jax.lax.scan(one_step, c, noise, unroll=unroll)

    # One copy of the step body: when recording, emit every pose and keep every record_every-th.
    carry, poses = jax.lax.scan(block, first, None, length=num_steps // size)
    poses = None if poses is None else poses.reshape((num_steps,) + poses.shape[2:])
    begin = first.state.physics.pose[None]
    trajectory = jnp.concatenate([begin, poses[record_every - 1 :: record_every]]) if record_every > 0 else None
    return step.finish(jnp, carry.sums, carry.state, genome, num_steps), trajectory


def evaluate(
    key: jax.Array,
    model: mjx.Model,
    genomes: MaskedNetwork,
    worlds: World,
    params: ModelParams,
    cfg: EnvConfig,
    record_every: int = 0,
    mesh: Mesh | None = None,
) -> tuple[EpisodeStats, jax.Array | None]:
    """Every (genome, world, params) triple of a batch, one episode each, with its own noise stream.

    genomes and worlds share the same leading batch shape (broadcast them first: see `broadcast_batch`); params'
    leading shape is a prefix of it (e.g. () for one setting, or per repeat; see `params.broadcast_params`). The results
    carry the batch's shape. Jit this (cfg, record_every and mesh static) or use `make_evaluator`.
    """
    batch_shape = genomes.hidden_mask.shape[:-1]
    keys = jax.random.split(key, math.prod(batch_shape)).reshape(batch_shape)
    return evaluate_with_keys(keys, model, genomes, worlds, params, cfg, record_every, mesh)


def evaluate_with_keys(
    keys: jax.Array,
    model: mjx.Model,
    genomes: MaskedNetwork,
    worlds: World,
    params: ModelParams,
    cfg: EnvConfig,
    record_every: int = 0,
    mesh: Mesh | None = None,
) -> tuple[EpisodeStats, jax.Array | None]:
    """`evaluate` with one key per episode, keys of the batch's shape. With a device mesh (one axis, "batch"),
    the flattened batch is padded to a multiple of the device count and split across the devices: every episode
    is independent, so the results are those of one device."""
    batch_shape = keys.shape
    size = math.prod(batch_shape)
    padded = size if mesh is None else -(-size // mesh.size) * mesh.size

    def flat(x):
        x = x.reshape((size,) + x.shape[len(batch_shape) :])
        x = jnp.concatenate([x, jnp.repeat(x[:1], padded - size, axis=0)]) if padded > size else x
        return x if mesh is None else jax.lax.with_sharding_constraint(x, NamedSharding(mesh, P("batch")))

    one = functools.partial(rollout, model=model, cfg=cfg, record_every=record_every)
    params = broadcast_params(jnp, params, batch_shape)
    leaves = jax.tree.map(flat, (keys, genomes, worlds, params))
    stats, trajectory = jax.vmap(lambda k, g, w, p: one(k, genome=g, world=w, params=p))(*leaves)
    return jax.tree.map(lambda x: x[:size].reshape(batch_shape + x.shape[1:]), (stats, trajectory))


def device_mesh(num_devices: int = 0) -> Mesh | None:
    """A one-axis ("batch") mesh over the first num_devices devices (0: all; across every host once
    jax.distributed is initialised); None for a single device, which keeps that program free of any sharding."""
    devices = jax.devices()
    count = len(devices) if num_devices == 0 else num_devices
    if count > len(devices):
        raise ValueError(f"{count} devices asked for, {len(devices)} available")
    return None if count == 1 else Mesh(np.array(devices[:count]), ("batch",))


def make_evaluator(cfg: EnvConfig, record_every: int = 0, mesh: Mesh | None = None):
    """`evaluate` jitted for this config's static part: f(key, model, genomes, worlds, params=None) -> (stats,
    trajectory), params defaulting to the config's own (`model_params.model_params`). Every caller whose config has
    the same static part shares one compiled function: the traced settings are the `params` argument, so other
    values never recompile. With a mesh, the inputs are first replicated on its devices (wherever they were),
    and the batch is split across them inside."""
    jitted = _evaluator(static_part(cfg), record_every, mesh)
    defaults = None if is_static_part(cfg) else model_params(cfg)

    def evaluator(key, model, genomes, worlds, params: ModelParams | None = None):
        return jitted(key, model, genomes, worlds, defaults if params is None else params)

    return evaluator


def precompile_evaluator(cfg: EnvConfig, record_every: int, mesh: Mesh | None, *args) -> None:
    """Compile `make_evaluator(cfg, record_every, mesh)` for these arguments (arrays or jax.ShapeDtypeStruct) ahead
    of its first call, e.g. in a thread while other work runs: the call then finds it compiled. Nothing to do
    with a mesh (its program is compiled at the first call)."""
    if mesh is None:
        _evaluator(static_part(cfg), record_every, None).lower(*args).compile()


@functools.lru_cache(maxsize=16)
def _evaluator(cfg: EnvConfig, record_every: int, mesh: Mesh | None):
    jitted = jax.jit(functools.partial(evaluate, cfg=cfg, record_every=record_every, mesh=mesh))
    if mesh is None:
        return jitted
    return lambda *args: jitted(*jax.device_put(args, NamedSharding(mesh, P())))


def broadcast_batch(genomes: MaskedNetwork, worlds: World, genome_axes: int, world_axes: int):
    """Cross product: genomes with `genome_axes` leading axes (e.g. runs, members) and worlds with `world_axes`
    leading axes (e.g. trials) become one batch of shape genome_shape + world_shape."""
    g_shape = genomes.hidden_mask.shape[:genome_axes]
    w_shape = jax.tree.leaves(worlds)[0].shape[:world_axes]
    traced = any(isinstance(x, jax.core.Tracer) for x in jax.tree.leaves((genomes, worlds)))
    xp = jnp if traced else np  # outside a trace, numpy: no eager program per leaf

    def expand_genome(x):
        x = xp.asarray(x).reshape(g_shape + (1,) * world_axes + x.shape[genome_axes:])
        return xp.broadcast_to(x, g_shape + w_shape + x.shape[genome_axes + world_axes :])

    def expand_world(x):
        x = xp.asarray(x).reshape((1,) * genome_axes + x.shape)
        return xp.broadcast_to(x, g_shape + w_shape + x.shape[genome_axes + world_axes :])

    return jax.tree.map(expand_genome, genomes), jax.tree.map(expand_world, worlds)
