"""Generation rows: one generation of the paper's experiment, the very one `python -m mjx_khepera.run` compiles
(evolution.generation), on MJX; the same generation with the CPU version's rollout; and from them the wall time
of one whole experiment (runs x generations x members x trials)."""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

import jax
import numpy as np

from mjx_khepera._src import cpu
from mjx_khepera._src.bench.result import GenerationRow, Generations, PaperExperiment
from mjx_khepera._src.config import DEFAULT, EnvConfig, ExperimentConfig
from mjx_khepera._src.evolution import generation as gen
from mjx_khepera._src.evolution.settings import run_plan, run_settings


def experiment(cfg: EnvConfig, args: argparse.Namespace) -> ExperimentConfig:
    """The benchmark's experiment: its world, --runs repeats of --members, --trials episodes per evaluation."""
    optimiser = dataclasses.replace(
        DEFAULT.optimiser,
        repeats=args.runs,
        population=args.members,
        episodes_per_evaluation=args.trials,
        generations=args.generations,
    )
    # Without an accelerator, the XLA:CPU devices made for the XLA:CPU rows (one per core) are JAX's devices: the
    # generation stays on one, as `python -m mjx_khepera.run` runs it on such a machine.
    devices = 1 if jax.default_backend() == "cpu" else DEFAULT.devices
    return dataclasses.replace(DEFAULT, env=cfg, optimiser=optimiser, devices=devices).validate()


def bench_generation_mjx(cfg: EnvConfig, args: argparse.Namespace) -> GenerationRow:
    """The experiment's jitted generation on the default device: compile (first call) apart, the median of
    --reps steady calls; with --paper-run, the whole experiment's generations as the pipeline runs them."""
    exp = experiment(cfg, args)
    plan = run_plan(exp)
    generation, settings, evolution = gen.make_generation(exp), run_settings(plan), gen.init_evolution(plan)
    start = time.perf_counter()
    evolution, _ = jax.block_until_ready(generation(evolution, settings))
    first_s = time.perf_counter() - start
    runs = []
    for _ in range(args.reps):
        start = time.perf_counter()
        evolution, _ = jax.block_until_ready(generation(evolution, settings))
        runs.append(time.perf_counter() - start)
    run_s = statistics.median(runs)
    compile_s = max(0.0, first_s - run_s)
    paper_run_s = None
    if args.paper_run:
        start = time.perf_counter()
        for _ in range(args.generations):
            evolution, _ = generation(evolution, settings)
            np.asarray(evolution.objectives)  # fetched each generation, as the pipeline's log does
        paper_run_s = compile_s + time.perf_counter() - start
    batch = args.runs * args.members * args.trials
    return GenerationRow(
        batch=batch, compile_s=compile_s, first_call_s=first_s, run_s=run_s, per_s=1.0 / run_s, paper_run_s=paper_run_s
    )


def bench_generation_cpu(cfg: EnvConfig, args: argparse.Namespace, sim: cpu.CpuSim) -> GenerationRow:
    """The same generation with the CPU version's rollout: the batch and the algorithm's step on JAX's CPU
    device, the episodes on MuJoCo C."""
    exp = experiment(cfg, args)
    host = jax.devices("cpu")[0]
    with jax.default_device(host):
        plan = run_plan(exp)
        settings, evolution = run_settings(plan), gen.init_evolution(plan)
        advance = jax.jit(gen.advance, static_argnums=(4, 5))
        times = []
        for r in range(2):  # the first includes the compile of the step (none where JAX's device is the CPU)
            start = time.perf_counter()
            _, k_eval, k_step = gen.split_keys(evolution)
            keys, genomes, worlds = gen.evaluation_batch(k_eval, evolution.population, settings, exp.env)
            stats, _ = cpu.evaluate(r, sim, jax.tree.map(np.asarray, genomes), worlds, settings.model, exp.env)
            scores = gen.objectives_from(
                stats.fitness.astype(np.float32), settings.episode_weight, evolution.population
            )
            num_hidden = exp.env.controller.num_hidden
            evolution = jax.block_until_ready(
                advance(k_step, evolution, scores, settings, exp.optimiser.algorithm, num_hidden)
            )[0]
            times.append(time.perf_counter() - start)
    batch = args.runs * args.members * args.trials
    return GenerationRow(batch=batch, compile_s=max(0.0, times[0] - times[1]), run_s=times[1])


def paper_experiment(generation: Generations, args: argparse.Namespace) -> PaperExperiment:
    """Wall time of one experiment: compile + generations x one generation's run time (or the measured run)."""
    g, c = generation.mjx, generation.cpu
    estimate = g.compile_s + args.generations * g.run_s
    measured = g.paper_run_s is not None
    work = f"{args.runs} runs x {args.generations} generations x {args.members} members x {args.trials} trials"
    return PaperExperiment(
        mjx=g.paper_run_s if measured else estimate,
        mjx_estimate=estimate,
        method="measured run (compile + generations)" if measured else "compile + generations x generation",
        work=f"{work} x {args.episode_s:g} s",
        cpu=None if c is None else c.compile_s + args.generations * c.run_s,
    )
