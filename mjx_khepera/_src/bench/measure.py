"""The benchmark's run (mjx-khepera bench, cli/benchmark.py): every program compiled, every row
measured, the outputs written."""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import jax
import jax.numpy as jnp
from mujoco import mjx

from mjx_khepera._src import cpu
from mjx_khepera._src.bench.generation_rows import bench_generation_cpu, bench_generation_mjx, paper_experiment
from mjx_khepera._src.bench.outputs import cpu_name, generation_line, markdown, plot, row_line, settings, versions
from mjx_khepera._src.bench.parity_rows import Parity, measure_parity, noisy_parity, parity_setup
from mjx_khepera._src.bench.result import BenchResult, Compile, Generations, Row, bench_json
from mjx_khepera._src.bench.setup import (
    _log,
    capped_episode,
    compile_all,
    env_config,
    evaluator_request,
    robot_steps,
    with_sim,
    xla_cpu_placement,
)
from mjx_khepera._src.bench.throughput import (
    bench_cpu,
    bench_mjx,
    bench_variants,
    choose_cpu_sim,
    variant_settings,
)
from mjx_khepera._src.config import EnvConfig
from mjx_khepera._src.files import write_json, write_text
from mjx_khepera._src.sim.arena import mjx_model

# Robot-steps per second per core of the JAX program on XLA:CPU and of the C twin, about what a shared 2-core
# development CPU (AMD EPYC) gave at batches 30-300 (benchmarks/NOTES.md): for the time a run without a GPU is
# announced to take, an estimate, not a promise.
CPU_RATE_PER_CORE = 0.05e6


def _sizes(text: str | None) -> list[int]:
    return [int(b) for b in text.split(",")] if text else []


def cpu_only_notice(args: argparse.Namespace) -> str | None:
    """Where JAX has no accelerator and the run is large (not --quick, over ten minutes at CPU_RATE_PER_CORE),
    a notice of what it will measure and about how long it will take; the run goes on without asking."""
    if args.quick or jax.default_backend() != "cpu":
        return None
    cfg = env_config(args)
    full = lambda b: robot_steps(cfg, b)  # noqa: E731
    capped = lambda b: min(full(b), args.cpu_max_steps)  # noqa: E731
    steps = sum(full(b) * (args.reps + 1) for b in _sizes(args.batches))
    steps += sum(capped(b) * (args.reps + 1) for b in _sizes(args.xla_cpu_batches))
    steps += 0 if args.skip_cpu else sum(capped(b) for b in _sizes(args.cpu_batches))
    cores = os.cpu_count() or 1
    seconds = steps / (CPU_RATE_PER_CORE * cores)
    if seconds < 600:
        return None
    largest = max(_sizes(args.batches) + _sizes(args.cpu_batches))
    return (
        f"note: JAX found no GPU here ({jax.devices()[0].device_kind}), so the MJX rows run on this CPU too. This "
        f"run goes up to batch {largest:,} ({steps:.2g} robot-steps in all): roughly {seconds / 3600:.1f} h on "
        f"{cores} cores. It starts now; Ctrl-C stops it. A look in about a minute: --quick; a shorter run: "
        "--batches 300 --cpu-batches 300."
    ).replace(f"{largest:,}", f"{largest:,}".replace(",", " "))


def compile_programs(cfg: EnvConfig, args: argparse.Namespace, model: mjx.Model, variants: list, xla) -> dict:
    """Every MJX and XLA:CPU evaluator the throughput and parity rows need, concurrently by default (the
    generation rows compile the experiment's own generation, alone)."""
    cache = {}
    requests = {("mjx", b): evaluator_request(cfg, model, b) for b in _sizes(args.batches)}
    mesh, placement = xla
    for b in _sizes(args.xla_cpu_batches):
        short = capped_episode(cfg, b, args.cpu_max_steps)
        requests[("xla_cpu", b)] = evaluator_request(short, model, b, mesh=mesh, placement=placement)
    if not args.skip_cpu:
        quiet, worlds, population = parity_setup(with_sim(cfg, episode_s=args.parity_episode_s))
        requests[("parity", 0)] = evaluator_request(quiet, model, 0, 1, (population, jax.tree.map(jnp.asarray, worlds)))
    for name, _, variant, variant_model_ in variants:
        for b in _sizes(args.variant_batches):
            requests[(name, b)] = evaluator_request(variant, variant_model_, b)
    start = time.perf_counter()
    compile_all(cache, requests, concurrent=not args.sequential_compile)
    cache["wall_s"] = time.perf_counter() - start
    return cache


def throughput_rows(cfg: EnvConfig, args: argparse.Namespace, model, cache: dict, xla, sim) -> tuple[list[Row], dict]:
    """The MJX, XLA:CPU and C twin rows, batch by batch, and the episodes' statistics (for the noisy parity)."""
    rows, stats = [], {}
    for batch in _sizes(args.batches):
        row, stats[("mjx", batch)] = bench_mjx(cfg, batch, args.reps, model, cache[("mjx", batch)])
        rows.append(_log(row, row_line(row)))
    for batch in _sizes(args.xla_cpu_batches):
        short = capped_episode(cfg, batch, args.cpu_max_steps)
        row, _ = bench_mjx(short, batch, args.reps, model, cache[("xla_cpu", batch)], xla[1], full=cfg)
        rows.append(_log(row, row_line(row)))
    for batch in _sizes(args.cpu_batches) if sim is not None else []:
        row, episodes = bench_cpu(cfg, batch, sim, args.cpu_max_steps)
        if episodes is not None:
            stats[("cpu", batch)] = episodes
        rows.append(_log(row, row_line(row)))
    return rows, stats


def generations(cfg: EnvConfig, args: argparse.Namespace, sim) -> Generations:
    """One generation of the experiment on MJX and, beside the C twin, with its rollout."""
    on_mjx = _log(g := bench_generation_mjx(cfg, args), generation_line("MJX", g))
    on_cpu = None if sim is None else _log(g := bench_generation_cpu(cfg, args, sim), generation_line("C twin", g))
    return Generations(on_mjx, on_cpu)


def run(args: argparse.Namespace) -> BenchResult:
    cfg = env_config(args)
    device = jax.devices()[0]
    xla = xla_cpu_placement(args.xla_cpu_devices) if args.xla_cpu_batches else (None, None)
    sim, probes = (None, []) if args.skip_cpu else choose_cpu_sim(cfg, args)
    model = mjx_model(cfg)
    variants = variant_settings(cfg, args)
    cache = compile_programs(cfg, args, model, variants, xla)
    compile_wall = Compile(concurrent=not args.sequential_compile, wall_s=cache.pop("wall_s"))
    rows, stats = throughput_rows(cfg, args, model, cache, xla, sim)
    generation = generations(cfg, args, sim)
    parity = None
    if sim is not None:
        paired = measure_parity(with_sim(cfg, episode_s=args.parity_episode_s), sim, model, cache[("parity", 0)])
        parity = Parity(paired, noisy_parity(stats))
    rows += bench_variants(variants, args, cache)
    result = BenchResult(
        device=device.device_kind,
        platform=device.platform,
        cpu=cpu_name(),
        cpu_threads=sim.nthread if sim else 0,
        cpu_count=os.cpu_count(),
        versions=versions(),
        settings=settings(cfg, sim, args),
        rows=tuple(rows),
        generation=generation,
        paper_experiment_s=paper_experiment(generation, args),
        compile=compile_wall,
        cpu_mode_probe=tuple(probes),
        xla_cpu_devices=len(jax.devices("cpu")[: args.xla_cpu_devices]) if args.xla_cpu_batches else 0,
        parity=parity,
    )
    if sim is not None:
        cpu.close_sim(sim)
    return result


def write(result: BenchResult, out: Path) -> None:
    """FILE.json, FILE.md (the table) and FILE.png (the plot)."""
    write_json(out, bench_json(result))
    write_text(out.with_suffix(".md"), markdown(result))
    plot(result, out.with_suffix(".png"))
