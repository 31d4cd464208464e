"""Throughput rows: steady-state MJX episodes on JAX's default device, the same program on XLA:CPU over every core,
and the C twin (MuJoCo C on all cores) in its fastest mode, batch by batch; MJX's rate over each CPU row and over
the best of them, and where MJX overtakes the best; MJX model-option variants."""

from __future__ import annotations

import argparse
import dataclasses
import math
import statistics
import time

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import mjx

from mjx_khepera._src import cpu
from mjx_khepera._src.bench.kernels import loop_body_kernels
from mjx_khepera._src.bench.outputs import probe_line, row_line
from mjx_khepera._src.bench.result import ModeProbe, Row
from mjx_khepera._src.bench.setup import _log, capped_episode, genomes, robot_steps, throughput_worlds, timed, with_sim
from mjx_khepera._src.config import ConfigError, EnvConfig, apply_overrides, from_dict, to_dict
from mjx_khepera._src.episode import rollout
from mjx_khepera._src.episode.model_params import model_params
from mjx_khepera._src.sim.arena import compile_model


def bench_mjx(
    cfg: EnvConfig, batch: int, reps: int, model: mjx.Model, compiled, placement=None, full: EnvConfig | None = None
) -> tuple[Row, rollout.EpisodeStats]:
    """Steady-state episodes of `batch` worlds on the compiled evaluator (compiled, seconds, concurrent), its
    arguments at `placement` (default: JAX's device; an XLA:CPU placement makes an "xla_cpu" row). full: the
    config whose episode a shorter `cfg` stands in for (its run time is scaled to it)."""
    compiled, compile_s, concurrent = compiled
    full = cfg if full is None else full
    key = jax.random.key(batch)
    worlds = jax.tree.map(jnp.asarray, throughput_worlds(cfg, batch))
    inputs = (genomes(key, batch, cfg), worlds, jax.tree.map(jnp.asarray, model_params(cfg)))
    model, inputs = jax.device_put((model, inputs), placement)
    call = lambda k: compiled(jax.device_put(k, placement), model, *inputs)  # noqa: E731
    (stats, _), first_s = timed(call, key)
    run_s = statistics.median([timed(call, jax.random.fold_in(key, r))[1] for r in range(reps)])
    devices = sorted(jax.tree.leaves(inputs)[0].devices(), key=lambda d: d.id)
    backend = "xla_cpu" if devices[0].platform == "cpu" and placement is not None else "mjx"
    rate = robot_steps(cfg, batch) / run_s
    row = Row(
        backend=backend,
        batch=batch,
        steps_per_s=rate,
        robot_s_per_s=rate * cfg.sim.timestep,
        run_s=run_s * full.sim.num_control_steps / cfg.sim.num_control_steps,
        first_call_s=first_s,
        compile_s=compile_s,
        episode_s=cfg.sim.episode_s,
        scaled=cfg.sim.episode_s < full.sim.episode_s,
        reps=reps,
        device=devices[0].device_kind,
        devices=len(devices),
        platform=devices[0].platform,
        compile_concurrent=concurrent,
        kernels_per_step=step_kernels(compiled, cfg),
    )
    return row, jax.tree.map(np.asarray, stats)


def step_kernels(compiled, cfg: EnvConfig) -> float | None:
    """The kernels one control step of the compiled evaluator launches (bench.kernels); None where its loop is not
    found."""
    by_opcode = loop_body_kernels(compiled.as_text(), cfg.sim.num_control_steps, rollout.noise_block(cfg.sim))
    return round(sum(by_opcode.values()), 1) if by_opcode else None


def bench_cpu(cfg: EnvConfig, batch: int, sim: cpu.CpuSim, max_steps: float) -> tuple[Row, rollout.EpisodeStats]:
    """One call of the C twin; a shorter episode (whole control periods) where the full one is too long."""
    short = capped_episode(cfg, batch, max_steps)
    worlds = throughput_worlds(cfg, batch)
    population = jax.tree.map(np.asarray, genomes(jax.random.key(batch), batch, cfg))
    start = time.perf_counter()
    stats, _ = cpu.evaluate(batch, sim, population, worlds, model_params(short), short)
    run_s = time.perf_counter() - start
    scaled = short.sim.num_control_steps < cfg.sim.num_control_steps
    rate = robot_steps(short, batch) / run_s
    row = Row(
        backend="cpu",
        batch=batch,
        steps_per_s=rate,
        robot_s_per_s=rate * short.sim.timestep,
        run_s=run_s * cfg.sim.num_control_steps / short.sim.num_control_steps,
        first_call_s=run_s,
        compile_s=0.0,
        episode_s=short.sim.episode_s,
        scaled=scaled,
        reps=1,
        threads=sim.nthread,
        mode=sim.mode,
    )
    return row, None if scaled else stats


def choose_cpu_sim(cfg: EnvConfig, args: argparse.Namespace) -> tuple[cpu.CpuSim, list[ModeProbe]]:
    """The CPU version in --cpu-mode, or with "auto" in the mode fastest on a 4 s episode of one mid batch."""
    modes = cpu.MODES if args.cpu_mode == "auto" else (args.cpu_mode,)
    batch = min(3000, max(int(b) for b in (args.cpu_batches or args.batches).split(",")))
    probe = with_sim(cfg, episode_s=min(cfg.sim.episode_s, 64 * cfg.sim.control_period))
    best, probes = None, []
    for mode in modes:
        start = time.perf_counter()
        sim = cpu.make_sim(cfg, args.cpu_threads, mode, args.cpu_ls_iterations, args.cpu_min_chunk)
        setup_s = time.perf_counter() - start
        rate = bench_cpu(probe, batch, sim, math.inf)[0].steps_per_s if len(modes) > 1 else None
        found = ModeProbe(mode=mode, batch=batch, episode_s=probe.sim.episode_s, steps_per_s=rate, setup_s=setup_s)
        probes.append(_log(found, probe_line(found)))
        if best is None or (rate or 0.0) > (best[1] or 0.0):
            if best is not None:
                cpu.close_sim(best[0])
            best = (sim, rate)
        else:
            cpu.close_sim(sim)
    return best[0], probes


VARIANT_FORM = "NAME:KEY=VALUE[,KEY=VALUE...], entries separated by ';' (EnvConfig keys, or opt.NAME for MjOption)"


def parse_variants(text: str) -> list[tuple[str, list[str]]]:
    """'unroll4:sim.scan_unroll=4;dt64:sim.timestep=0.064' -> [(name, overrides)]; a ConfigError naming the entry
    that is not of that form, or a name given twice."""
    out = []
    for item in filter(None, (part.strip() for part in text.split(";"))):
        name, colon, body = item.partition(":")
        overrides = [kv.strip() for kv in body.split(",") if kv.strip()]
        if not colon or not name.strip() or not overrides or any("=" not in kv for kv in overrides):
            raise ConfigError(f"--variants {item!r}: write {VARIANT_FORM}")
        if name in (n for n, _ in out):
            raise ConfigError(f"--variants: the name {name!r} is given twice")
        out.append((name.strip(), overrides))
    return out


def variant_model(cfg: EnvConfig, overrides: list[str], name: str = "") -> mujoco.MjModel:
    """The arena model with "opt.*" overrides: opt.disable=warmstart+passive sets mjtDisableBit flags,
    opt.NAME=VALUE sets a numeric MjOption field; a ConfigError for a flag or field MuJoCo lacks, or no number."""
    model = compile_model(cfg)
    for key, _, value in (o.partition("=") for o in overrides if o.startswith("opt.")):
        field, where = key.removeprefix("opt."), f"--variants {name}:{key}={value}"
        if field == "disable":
            for flag in value.split("+"):
                bit = getattr(mujoco.mjtDisableBit, f"mjDSBL_{flag.upper()}", None)
                if bit is None:
                    raise ConfigError(f"{where}: {flag!r} is not a MuJoCo disable flag (mjtDisableBit: e.g. warmstart)")
                model.opt.disableflags |= int(bit)
            continue
        current = getattr(model.opt, field, None)
        if isinstance(current, bool) or not isinstance(current, (int, float)):
            raise ConfigError(f"{where}: {field!r} is not a numeric MuJoCo option (MjOption: e.g. timestep)")
        try:
            setattr(model.opt, field, type(current)(float(value)))
        except ValueError:
            raise ConfigError(f"{where}: not a number") from None
    return model


def variant_settings(cfg: EnvConfig, args: argparse.Namespace) -> list[tuple[str, list[str], EnvConfig, mjx.Model]]:
    """(name, overrides, config, MJX model) of each --variants entry: EnvConfig overrides and model options; a
    ConfigError naming the entry whose settings cannot be."""
    return [
        (name, overrides, variant, mjx.put_model(model)) for name, overrides, variant, model in _variants(cfg, args)
    ]


def _variants(cfg: EnvConfig, args: argparse.Namespace) -> list[tuple[str, list[str], EnvConfig, mujoco.MjModel]]:
    out = []
    for name, overrides in parse_variants(args.variants):
        env_overrides = [o for o in overrides if not o.startswith("opt.")]
        try:
            variant = from_dict(EnvConfig, apply_overrides(to_dict(cfg), env_overrides), "env").validate()
        except ConfigError as error:
            raise ConfigError(f"--variants {name}: {error}") from None
        out.append((name, overrides, variant, variant_model(variant, overrides, name)))
    return out


def check_variants(cfg: EnvConfig, args: argparse.Namespace) -> None:
    """Every --variants entry's settings made (their MuJoCo models compiled, not put on a device): a ConfigError
    before anything is measured."""
    _variants(cfg, args)


def bench_variants(variants: list, args: argparse.Namespace, cache: dict) -> list[Row]:
    """MJX at --variant-batches under each variant's settings."""
    rows = []
    for name, overrides, variant, model in variants:
        for batch in (int(b) for b in args.variant_batches.split(",")):
            row, _ = bench_mjx(variant, batch, args.reps, model, cache[(name, batch)])
            row = dataclasses.replace(row, variant=name, overrides=tuple(overrides))
            rows.append(_log(row, row_line(row)))
    return rows
