"""`rollout.evaluate` for numpy on the CPU: the same episodes, batched over worlds, with MuJoCo C physics.

The same batch of (genome, world) pairs through the same control step (`episode.step`: readings, controller,
terms, score and sums, the very functions the JAX path runs, called with `xp=numpy` on a whole batch at once),
returning the same `EpisodeStats` (numpy arrays inside). Only the physics (cpu/c_sim.py) and the noise are its own.

Noise comes from numpy's Generator: other draws than JAX, the same distributions. Float64 throughout (MuJoCo C's
precision) but for the float32 clock; MJX runs in float32, so paths agree to float32 round-off, not bit for bit.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import jax
import mujoco
import numpy as np

from mjx_khepera._src.config import EnvConfig
from mjx_khepera._src.cpu.c_sim import CpuSim, Stepper, physics_step, resolve, worker_resources
from mjx_khepera._src.episode import step
from mjx_khepera._src.episode.model_params import ModelParams, broadcast_params
from mjx_khepera._src.episode.step import EpisodeStats
from mjx_khepera._src.sim import env, kinematics
from mjx_khepera._src.sim.arena import World, arena_boxes, source_at
from pde.genome import MaskedNetwork


class _Batch(NamedTuple):
    """The flattened inputs, float64: genome, world, and what follows from the world alone."""

    genome: MaskedNetwork
    world: World
    params: ModelParams
    boxes: np.ndarray  # (B, 4 + n, 4) what the IR rays see
    mocap: np.ndarray  # (B, 1, 3 n) obstacle centres, as the rollout's control
    models: list | None  # B references to the one MjModel (the rollout's per-world list); None in transit


class _Physics(NamedTuple):
    qpos: np.ndarray  # (B, 3) x, y, heading
    wheel_speed: np.ndarray  # (B, 2) rad/s, actual (after the ramp, before slip)
    warmstart: np.ndarray  # (B, 3) qacc of the last physics step
    diverged: np.ndarray  # (B,) bool, sticky
    step: int  # control steps taken (one clock for the batch)

    @property
    def pose(self) -> np.ndarray:
        return self.qpos


def _flatten(
    genomes: MaskedNetwork, worlds: World, params: ModelParams, model: mujoco.MjModel, cfg: EnvConfig
) -> tuple[_Batch, tuple]:
    """Flatten the batch axes and convert to numpy float64 (weights in float32 convert exactly)."""
    batch_shape = np.shape(genomes.hidden_mask)[:-1]
    size = math.prod(batch_shape)
    flat = lambda x, dtype: np.asarray(x, dtype).reshape((size,) + np.shape(x)[len(batch_shape) :])
    types = (np.float64, np.float64, bool, np.float64, np.float64)
    genome = MaskedNetwork(*(flat(x, t) for x, t in zip(genomes, types)))
    world = World(*(flat(x, t) for x, t in zip(worlds, (np.float64, bool, np.float64, np.float32))))
    params = broadcast_params(np, params, batch_shape)
    params = jax.tree.map(lambda x: flat(x, bool if np.asarray(x).dtype == bool else np.float64), params)
    heights = np.array([o.height / 2 for o in cfg.arena.obstacles]).reshape(-1, 1)
    mocap = np.concatenate([world.obstacle_xy, np.broadcast_to(heights, world.obstacle_xy.shape[:-1] + (1,))], -1)
    boxes = arena_boxes(np, cfg.arena, world.obstacle_xy).astype(np.float64)
    batch = _Batch(genome, world, params, boxes, np.ascontiguousarray(mocap.reshape(size, 1, -1)), [model] * size)
    return batch, batch_shape


def _chunk(batch: _Batch, start: int, stop: int) -> _Batch:
    cut = lambda x: x[start:stop]
    return _Batch(
        MaskedNetwork(*map(cut, batch.genome)), World(*map(cut, batch.world)), jax.tree.map(cut, batch.params),
        cut(batch.boxes), cut(batch.mocap), cut(batch.models),
    )  # fmt: skip


def _reset(rng: np.random.Generator, batch: _Batch, cfg: EnvConfig) -> _Physics:
    """Start poses: the world's, or like env.random_pose where random_start (the first of RANDOM_START_CANDIDATES
    uniform poses that env.start_allowed)."""
    size, count, margin = batch.world.start_pose.shape[0], env.RANDOM_START_CANDIDATES, env.start_margin(cfg)
    xy = rng.uniform(-margin, margin, (size, count, 2))
    heading = rng.uniform(-np.pi, np.pi, (size, count, 1))
    w, radius = batch.world, batch.params.task.success_radius[:, None]
    random = env.first_allowed(np, xy, heading, w.source_xy[:, :1], w.obstacle_xy, radius, cfg)
    qpos = np.where(w.random_start[:, None], random, w.start_pose)
    return _Physics(qpos, np.zeros((size, 2)), np.zeros((size, 3)), np.zeros(size, bool), 0)


def _sense(rng: np.random.Generator, batch: _Batch, cfg: EnvConfig, physics: _Physics) -> env.Readings:
    """env.sense for the whole batch: the same readings (`env.readings`), numpy's normals."""
    size = physics.qpos.shape[0]
    noise = (lambda: rng.standard_normal((size, 8))) if cfg.sim.noise else (lambda: np.zeros((size, 8)))
    time = env.time_s(np, physics.step, cfg)
    source = source_at(batch.world.source_xy, time, cfg.arena.source_period_s, np).astype(np.float64)
    ir_noise = noise()  # drawn before the light's, as ever
    return env.readings(np, physics.qpos, source, batch.boxes, ir_noise, noise(), batch.params.world, cfg)


def _drive(rng: np.random.Generator, stepper: Stepper, batch: _Batch, physics: _Physics, command, cfg: EnvConfig):
    """env.step for the batch: cfg.sim.substeps physics steps, each with its ramp step and fresh slip noise; the
    move is checked by MuJoCo C's collision detection ("stop", "slide") or stepped by MuJoCo C ("solver"), then
    env.escaped's divergence test. Returns the physics and the encoders' mean speeds (B, 2) as in env.step. A
    world with a non-finite command is flagged and held still, so no NaN reaches MuJoCo (which would silently
    reset that world)."""
    qpos, actual, warmstart, diverged, steps = physics
    qvel, dt, encoders = np.zeros_like(qpos), cfg.sim.timestep, []
    for _ in range(cfg.sim.substeps):
        slip = rng.uniform(-1.0, 1.0, command.shape) if cfg.sim.noise else np.zeros(command.shape)
        actual, wheels, move = kinematics.wheel_move(np, qpos[:, 2], actual, command, slip, batch.params.world, cfg)
        finite = np.all(np.isfinite(move), -1)
        diverged = diverged | ~finite
        move = np.where(finite[:, None], move, 0.0)
        if cfg.robot.wall_contact == "solver":
            qpos, qvel, warmstart = physics_step(stepper, batch.models, batch.mocap, qpos, move / dt, warmstart, dt)
            encoders.append(wheels)
        else:
            moved, (mode, radius) = qpos + move, (cfg.robot.wall_contact, cfg.robot.body_radius)
            qpos, blocked = resolve(
                stepper,
                batch.models,
                batch.mocap,
                batch.boxes,
                qpos,
                moved,
                mode,
                radius,
                batch.params.world.wedge_rule,
            )
            encoders.append(np.where(blocked[:, None], 0.0, wheels))
    measured = np.mean(encoders, axis=0) / batch.params.world.max_wheel_speed[:, None]
    return _Physics(qpos, actual, warmstart, diverged | env.escaped(np, qpos, qvel, cfg), steps + 1), measured


def _episodes(rng, stepper: Stepper, batch: _Batch, cfg: EnvConfig, record_every: int):
    """Run one chunk's episodes through the one control step (`episode.step`), MuJoCo C's physics and numpy's
    noise; returns flat EpisodeStats and the (B, T, 3) trajectory or None."""
    sense = functools.partial(_sense, rng, batch, cfg)
    drive = lambda physics, command: _drive(rng, stepper, batch, physics, command, cfg)  # noqa: E731
    physics = _reset(rng, batch, cfg)
    state = step.observed(np, physics, batch.world, sense(physics), batch.params, cfg)
    sums, poses = step.no_sums(np, state), [physics.qpos]
    for _ in range(cfg.sim.num_control_steps):
        state, sums, _ = step.episode_step(np, drive, sense, state, sums, batch.genome, batch.params, cfg)
        if record_every > 0 and state.physics.step % record_every == 0:
            poses.append(state.physics.qpos)
    stats = step.finish(np, sums, state, batch.genome, cfg.sim.num_control_steps)
    return stats, np.stack(poses, 1) if record_every > 0 else None


def num_chunks(sim: CpuSim, size: int) -> int:
    """How many workers a batch of `size` worlds is cut over (1 in pool mode)."""
    workers = 1 if sim.mode == "pool" else sim.nthread
    return max(1, min(workers, size // sim.min_chunk))


def _remote_episodes(seed: np.random.SeedSequence, batch: _Batch, cfg: EnvConfig, record_every: int):
    """_episodes in a worker process, on its own model and stepper."""
    model, stepper = worker_resources()
    batch = batch._replace(models=[model] * batch.boxes.shape[0])
    return _episodes(np.random.default_rng(seed), stepper, batch, cfg, record_every)


def _run_chunks(sim: CpuSim, batch: _Batch, seed: int, cfg: EnvConfig, record_every: int) -> list:
    size = batch.boxes.shape[0]
    count = num_chunks(sim, size)
    bounds = np.linspace(0, size, count + 1).astype(int)
    seeds = np.random.SeedSequence(seed).spawn(count)
    chunks = [_chunk(batch, bounds[i], bounds[i + 1]) for i in range(count)]
    if sim.mode == "processes":
        jobs = [(seeds[i], chunks[i]._replace(models=None), cfg, record_every) for i in range(count)]
        return list(sim.executor.map(_remote_episodes, *zip(*jobs)))
    steppers = sim.steppers if sim.mode == "threads" else sim.steppers * count
    jobs = [(np.random.default_rng(seeds[i]), steppers[i], chunks[i], cfg, record_every) for i in range(count)]
    if count == 1:
        return [_episodes(*jobs[0])]
    return list(sim.executor.map(lambda job: _episodes(*job), jobs))


def evaluate(
    seed: int,
    sim: CpuSim,
    genomes: MaskedNetwork,
    worlds: World,
    params: ModelParams,
    cfg: EnvConfig,
    record_every: int = 0,
) -> tuple[EpisodeStats, np.ndarray | None]:
    """`rollout.evaluate` on the CPU: every (genome, world, params) triple of a batch (genomes and worlds of the
    same leading shape, params of a prefix of it; numpy or JAX arrays), one episode each. Returns `EpisodeStats`
    of that shape and, if record_every > 0, the start pose and the pose after every record_every control steps,
    (..., 1 + num_steps // record_every, 3) (else None).
    Each chunk draws its noise from its own stream of `seed`: the draws depend on the chunking, not the law."""
    if sim.model.nmocap != len(cfg.arena.obstacles) or sim.model.opt.timestep != cfg.sim.timestep:
        raise ValueError("this CpuSim was made for another arena or timestep: make_sim(cfg) with this cfg")
    batch, batch_shape = _flatten(genomes, worlds, params, sim.model, cfg)
    results = _run_chunks(sim, batch, seed, cfg, record_every)
    join = lambda *parts: np.concatenate(parts).reshape(batch_shape + parts[0].shape[1:])  # noqa: E731
    stats = jax.tree.map(join, *[r[0] for r in results])
    return stats, join(*[r[1] for r in results]) if record_every > 0 else None
