"""Episodes: a fixed-length `lax.scan` of sense -> network -> drive, vmapped over any batch of (genome, world).

`rollout` runs one genome in one world under one `ModelParams`; `evaluate` runs a whole batch (population x
repeats x trials x worlds, any leading shape, each episode with its own params) in one jitted call, compiled
for the config's static part only. The scan carries sums, not histories: the episode's fitness terms, the
first time the robot reached the source in each period of the source schedule, the time spent there, and a
sticky divergence flag. A trajectory is recorded only when asked, every `record_every` control steps.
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

from mjx_khepera.config import EnvConfig, is_static_part, static_part
from mjx_khepera.control.network import control
from mjx_khepera.episode.model_params import ModelParams, broadcast_params, model_params
from mjx_khepera.sim import env
from mjx_khepera.sim.arena import World, schedule_index
from mjx_khepera.tasks import StepTerms, step_terms, task_of
from pde.genome import MaskedNetwork, hidden_units_used


class EpisodeStats(NamedTuple):
    """Per-episode results. Fitness is NaN where the world diverged: it can never be averaged in silently."""

    fitness: jax.Array  # () mean per-step score of the configured behaviour (formula 1 or 2)
    terms: StepTerms  # episode means of each term
    first_reach_s: jax.Array  # (num_segments,) first time (s) within success radius of each period's source; NaN
    time_in_source_s: jax.Array  # () seconds spent within the success radius
    diverged: jax.Array  # () bool
    final_pose: jax.Array  # (3,)
    hidden_units: jax.Array  # () int, formula (3)


class _Carry(NamedTuple):
    state: env.EnvState
    key: jax.Array
    fitness_sum: jax.Array
    terms_sum: StepTerms
    first_reach_s: jax.Array
    time_in_source_s: jax.Array


class StepRecord(NamedTuple):
    """What one control step sensed and did (episode/trace.py stacks them; the rollout keeps only sums)."""

    time_s: jax.Array  # () s, when the readings were taken
    pose: jax.Array  # (3,) x, y (m), heading (rad) then
    readings: env.Readings
    observation: jax.Array  # (num_inputs,) the network's inputs
    command: jax.Array  # (2,) wheel commands in [-1, 1]
    encoders: jax.Array  # (2,) the wheels' measured speeds over the period, fraction of the maximum


def control_step(
    carry: _Carry, genome: MaskedNetwork, world: World, params: ModelParams, model: mjx.Model, cfg: EnvConfig
) -> tuple[_Carry, StepRecord]:
    """Sense, decide, drive for one control period, then score it: the task's score (formula (1) or (2)'s
    summand) from the readings taken before the move and the wheel speeds during it (commanded or measured)."""
    task = task_of(cfg)
    key, k_sense, k_step = jax.random.split(carry.key, 3)
    readings = env.sense(k_sense, carry.state, world, params.world, cfg)
    observation = task.observe(jnp, readings, params.world)
    command = control(jnp, genome, observation, params.controller)
    state, encoders = env.step(k_step, model, carry.state, command, params.world, cfg)
    terms = step_terms(jnp, command, encoders, readings.ir, readings.light, readings.rf_strength, *params[:2])
    score = task.score(jnp, terms)
    live = ~state.diverged
    inside = (jnp.sum((env.pose(state)[:2] - readings.source) ** 2) <= params.task.success_radius**2) & live
    segment = schedule_index(env.time_s(carry.state, cfg), cfg.arena.source_period_s, world.source_xy.shape[0], jnp)
    first = carry.first_reach_s[segment]
    first = jnp.where(inside & jnp.isnan(first), env.time_s(state, cfg), first)
    record = StepRecord(env.time_s(carry.state, cfg), env.pose(carry.state), readings, observation, command, encoders)
    return _Carry(
        state=state,
        key=key,
        fitness_sum=carry.fitness_sum + jnp.where(live, score, 0.0),
        terms_sum=jax.tree.map(lambda s, t: s + jnp.where(live, t, 0.0), carry.terms_sum, terms),
        first_reach_s=carry.first_reach_s.at[segment].set(first),
        time_in_source_s=carry.time_in_source_s + jnp.where(inside, cfg.sim.control_period, 0.0),
    ), record


def start(key: jax.Array, model: mjx.Model, world: World, params: ModelParams, cfg: EnvConfig) -> _Carry:
    """An episode's first carry: the reset state and empty sums."""
    k_reset, k_run = jax.random.split(key)
    state = env.reset(k_reset, model, world, params.task.success_radius, cfg)
    zeros = StepTerms(*([jnp.float32(0.0)] * len(StepTerms._fields)))
    nan = jnp.full(world.source_xy.shape[0], jnp.nan, jnp.float32)
    return _Carry(state, k_run, jnp.float32(0.0), zeros, nan, jnp.float32(0.0))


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
    body = functools.partial(control_step, genome=genome, world=world, params=params, model=model, cfg=cfg)
    num_steps, unroll = cfg.sim.num_control_steps, cfg.sim.scan_unroll

    def one_step(c: _Carry, _) -> tuple[_Carry, jax.Array | None]:
        c, _ = body(c)
        return c, (env.pose(c.state) if record_every > 0 else None)

    # One copy of the step body: when recording, emit every pose and keep every record_every-th.
    carry, poses = jax.lax.scan(one_step, first, None, length=num_steps, unroll=unroll)
    begin = env.pose(first.state)[None]
    trajectory = jnp.concatenate([begin, poses[record_every - 1 :: record_every]]) if record_every > 0 else None
    return _finish(carry, genome, num_steps), trajectory


def _finish(carry: _Carry, genome: MaskedNetwork, num_steps: int) -> EpisodeStats:
    diverged = carry.state.diverged
    mean = carry.fitness_sum / num_steps
    return EpisodeStats(
        fitness=jnp.where(diverged, jnp.nan, mean),
        terms=jax.tree.map(lambda s: s / num_steps, carry.terms_sum),
        first_reach_s=carry.first_reach_s,
        time_in_source_s=carry.time_in_source_s,
        diverged=diverged,
        final_pose=env.pose(carry.state),
        hidden_units=hidden_units_used(genome),
    )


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

    def expand_genome(x):
        x = x.reshape(g_shape + (1,) * world_axes + x.shape[genome_axes:])
        return jnp.broadcast_to(x, g_shape + w_shape + x.shape[genome_axes + world_axes :])

    def expand_world(x):
        x = jnp.asarray(x).reshape((1,) * genome_axes + x.shape)
        return jnp.broadcast_to(x, g_shape + w_shape + x.shape[genome_axes + world_axes :])

    return jax.tree.map(expand_genome, genomes), jax.tree.map(expand_world, worlds)
