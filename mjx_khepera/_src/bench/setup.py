"""The benchmark's world, batches and compiled programs (shared by the throughput, generation and parity rows)."""

from __future__ import annotations

import argparse
import dataclasses
import functools
import time
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec
from mujoco import mjx

import pde
from mjx_khepera._src.config import (
    PAPER_OBSTACLES,
    ArenaConfig,
    EnvConfig,
    TaskConfig,
    apply_overrides,
    from_dict,
    shift_names,
    static_part,
    to_dict,
)
from mjx_khepera._src.control.network import NUM_OUTPUTS
from mjx_khepera._src.episode import rollout
from mjx_khepera._src.episode.model_params import model_params
from mjx_khepera._src.sim.arena import World, make_world, stack_worlds
from mjx_khepera._src.tasks import task_of

STARTS = ("TL", "TR", "BL", "BR", "CO")  # paper IV.D
SHIFTS = tuple(shift_names(0.05).values())  # paper IV.D: the obstacles in place and X+-0.05, Z+-0.05


def env_config(args: argparse.Namespace) -> EnvConfig:
    """The benchmark's world: the paper's settings, the robustness obstacles, and the flags' overrides."""
    base = EnvConfig(arena=ArenaConfig(obstacles=PAPER_OBSTACLES), task=TaskConfig(behaviour=args.behaviour))
    flags = {
        "sim.timestep": args.timestep,
        "sim.control_period": args.control_period,
        "sim.solver_iterations": args.solver_iterations,
        "sim.solver_ls_iterations": args.ls_iterations,
        "sim.scan_unroll": args.unroll,
        "sim.episode_s": args.episode_s,
    }
    overrides = [f"{k}={v}" for k, v in flags.items() if v is not None] + args.set
    return from_dict(EnvConfig, apply_overrides(to_dict(base), overrides), "env").validate()


def with_sim(cfg: EnvConfig, **changes) -> EnvConfig:
    return dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, **changes)).validate()


def throughput_worlds(cfg: EnvConfig, batch: int) -> World:
    """Every start pose in every obstacle placement of the robustness tests, tiled to `batch` worlds."""
    variants = [make_world(cfg, start=s, obstacle_shift=shift) for shift in SHIFTS for s in STARTS]
    return stack_worlds([variants[i % len(variants)] for i in range(batch)])


def genomes(key: jax.Array, batch: int, cfg: EnvConfig) -> pde.MaskedNetwork:
    """Random networks as the paper's step 2.0 (what generation 0 evaluates)."""
    return pde.init_population(
        key, batch, task_of(cfg).num_inputs, cfg.controller.num_hidden, NUM_OUTPUTS, min_hidden=1
    )


def robot_steps(cfg: EnvConfig, batch: int) -> int:
    return batch * cfg.sim.num_control_steps * cfg.sim.substeps


def capped_episode(cfg: EnvConfig, batch: int, max_steps: float) -> EnvConfig:
    """cfg, or with a shorter episode (whole control periods) where a batch's full one exceeds max_steps
    robot-steps: the CPU rows time that and scale it to the full episode (the rate is per step either way)."""
    if robot_steps(cfg, batch) <= max_steps:
        return cfg
    steps = max(1, int(max_steps // (batch * cfg.sim.substeps)))
    return with_sim(cfg, episode_s=steps * cfg.sim.control_period)


def compile_mjx(fn, *args) -> tuple[object, float]:
    """(compiled, seconds to lower and compile)."""
    start = time.perf_counter()
    compiled = jax.jit(fn).lower(*args).compile()
    return compiled, time.perf_counter() - start


def timed(fn, *args) -> tuple[object, float]:
    start = time.perf_counter()
    out = jax.block_until_ready(fn(*args))
    return out, time.perf_counter() - start


def evaluator_request(
    cfg: EnvConfig, model: mjx.Model, batch: int, record_every: int = 0, inputs=None, mesh=None, placement=None
):
    """(function, example arguments) to compile rollout.evaluate for `batch` worlds (inputs: genomes, worlds;
    the config's traced settings are appended as the params argument). mesh: split the batch over its devices
    (rollout.evaluate's); placement: where the arguments live (a device or sharding; default JAX's device)."""
    if inputs is None:
        inputs = (genomes(jax.random.key(batch), batch, cfg), jax.tree.map(jnp.asarray, throughput_worlds(cfg, batch)))
    inputs = (*inputs, jax.tree.map(jnp.asarray, model_params(cfg)))
    evaluate = functools.partial(rollout.evaluate, cfg=static_part(cfg), record_every=record_every, mesh=mesh)
    arguments = (jax.random.key(0), model, *inputs)
    return evaluate, arguments if placement is None else jax.device_put(arguments, placement)


def xla_cpu_placement(count: int) -> tuple[Mesh | None, object]:
    """(mesh, placement) of the XLA:CPU rows: up to `count` of the host's XLA:CPU devices, the batch split over
    them as the pipeline splits it over GPUs (rollout.evaluate's mesh), the arguments replicated on them."""
    devices = jax.devices("cpu")[:count]
    if len(devices) == 1:
        return None, devices[0]
    mesh = Mesh(np.array(devices), ("batch",))
    return mesh, NamedSharding(mesh, PartitionSpec())


def compile_all(cache: dict, requests: dict, concurrent: bool) -> None:
    """Compile every request missing from the cache (key -> (compiled, seconds)). Concurrently, XLA compiles
    in parallel (it releases the GIL; tracing does not), which saves minutes of GPU time on a many-core
    host; each program's compile time is then its wall time under that contention, an upper bound."""
    todo = {key: request for key, request in requests.items() if key not in cache}
    concurrent = concurrent and len(todo) > 1
    if concurrent:
        with ThreadPoolExecutor(len(todo)) as pool:
            futures = {key: pool.submit(compile_mjx, fn, *args) for key, (fn, args) in todo.items()}
            cache.update({key: (*future.result(), True) for key, future in futures.items()})
    else:
        cache.update({key: (*compile_mjx(fn, *args), False) for key, (fn, args) in todo.items()})


T = TypeVar("T")


def _log(row: T, line: str) -> T:
    """Print one measurement's line as it is made (bench.report's words); return its row."""
    print(line, flush=True)
    return row
