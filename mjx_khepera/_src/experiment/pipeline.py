"""One experiment of the paper, end to end: evolve every repeat, test the Pareto controllers, write the results.

The device runs each generation (rollout of every member of every repeat, then the PDE step) as one jitted
call; this module only loops over generations, shows progress, checkpoints, and writes files. A checkpoint is
taken every `output.checkpoint_every` generations, so `resume=True` continues an interrupted run to exactly the
result of an uninterrupted one (each generation is the same compiled function of the same saved state).
"""

from __future__ import annotations

import dataclasses
import sys
import threading
import time
from pathlib import Path

import jax
import numpy as np

from mjx_khepera._src.compile_cache import enable_compilation_cache
from mjx_khepera._src.config import HELD_OUT_FROM, ExperimentConfig, to_dict
from mjx_khepera._src.evolution import checkpoint
from mjx_khepera._src.evolution.algorithms import algorithm_of
from mjx_khepera._src.evolution.generation import generation_of, init_evolution, make_generations, run_population
from mjx_khepera._src.evolution.settings import RunPlan, RunSettings, run_plan, run_settings
from mjx_khepera._src.experiment import assess, budget, compiles, records, run_folder
from mjx_khepera._src.experiment.interrupt import Interrupted, deferred_interrupts, signalled, stoppable
from mjx_khepera._src.experiment.outdir import CHECKPOINT
from mjx_khepera._src.experiment.progress import Progress
from mjx_khepera._src.files import write_json
from mjx_khepera._src.provenance import provenance
from mjx_khepera._src.reporting import csv_files, report, result_files
from mjx_khepera._src.reporting.comparison import sweep_section
from mjx_khepera._src.reporting.results import Protocol, Provenance, Summary, Timing
from mjx_khepera._src.reporting.validity import validity
from mjx_khepera._src.sim.arena import mjx_model


def evolve_all(plan: RunPlan, settings: RunSettings, out: Path, resume: bool, stop_after: int | None, bar: Progress):
    """The generation loop with checkpoints. Returns the final Evolution, its log rows, its timings (over every
    sitting: a checkpoint records the seconds spent so far) and the earlier sittings' seconds. Each device call
    runs up to `optimiser.generations_per_call` generations (fewer to end at `total` or `stop_after`); checkpoints
    and the log are written after the call in which a multiple of `output.checkpoint_every` is reached."""
    cfg, t0 = plan.cfg, time.perf_counter()
    bar.phase("building the populations" + (" (resuming)" if resume else ""))
    if resume:
        evolution, log = checkpoint.load_checkpoint(out / CHECKPOINT, cfg)
        log_rows, earlier = csv_files.log_from_json(log), checkpoint.load_sittings(out / CHECKPOINT)
    else:
        evolution, log_rows, earlier = init_evolution(plan, settings.algorithm), [], checkpoint.Sittings()
    generations = make_generations(cfg)
    done, total, every = generation_of(evolution), cfg.optimiser.generations, cfg.output.checkpoint_every
    t1, calls = time.perf_counter(), []  # (seconds, generations) of each call
    if done < total:
        bar.phase("compiling the generation (the first one runs with it)")
    with deferred_interrupts() as interrupt:  # Ctrl-C: finish this call, checkpoint, stop
        while done < total:
            end = min(total, stop_after) if stop_after is not None and stop_after > done else total
            count = min(cfg.optimiser.generations_per_call, end - done)
            tick = time.perf_counter()
            evolution, objectives, history = jax.block_until_ready(generations(evolution, settings, count))
            calls.append((time.perf_counter() - tick, count))
            before, (objectives, history) = done, jax.tree.map(np.asarray, (objectives, history))  # one fetch
            for i in range(count):
                done += 1
                generation = jax.tree.map(lambda x: x[i], history)
                rows = records.generation_rows(done, objectives[i], generation, cfg.env.controller.num_hidden)
                log_rows += rows
                bar.generation(done, rows, last_of_call=i == count - 1)
            stop = interrupt.requested or (stop_after is not None and stop_after <= done < total)
            if done // every > before // every or done == total or stop:
                checkpoint.save_checkpoint(
                    out / CHECKPOINT, evolution, csv_files.log_json(log_rows), cfg, _sittings(earlier, calls, t0, t1)
                )
                csv_files.write_generations(out / "generations.csv", log_rows)
            if stop:
                bar.close()
                raise Interrupted(done, total, signum=interrupt.signum)
    bar.close()
    spent = _sittings(earlier, calls, t0, t1)
    timing = {"compile_s": spent.compile_s, "generation_s": _steady(calls), "evolution_s": spent.evolution_s}
    return evolution, log_rows, timing | {"sittings": spent.sittings}, earlier.compile_s + earlier.evolution_s


def _steady(calls: list[tuple[float, int]]) -> float:
    """Seconds per generation once compiled: the median over the calls after the first (0 with one call)."""
    return float(np.median([s / n for s, n in calls[1:]])) if len(calls) > 1 else 0.0


def _sittings(
    earlier: checkpoint.Sittings, calls: list[tuple[float, int]], t0: float, t1: float
) -> checkpoint.Sittings:
    """The evolution's seconds over every sitting so far: the earlier ones' (from the checkpoint) and this one's,
    whose first call compiles (unless this process compiled the same config before) and later ones do not."""
    first_compile = max(0.0, calls[0][0] - _steady(calls) * calls[0][1]) if calls else 0.0
    return checkpoint.Sittings(
        compile_s=earlier.compile_s + first_compile + (t1 - t0),
        evolution_s=earlier.evolution_s + time.perf_counter() - t1 - first_compile,  # the loop, compile excluded
        sittings=earlier.sittings + 1,
    )


def run_experiment(
    cfg: ExperimentConfig,
    out: str | Path,
    resume: bool = False,
    stop_after: int | None = None,
    progress: bool = True,
    overwrite: bool = False,
    cache: bool = True,
) -> Summary:
    """Evolve, test and write everything under `out`; returns its `Summary` (summary.json's content). A folder
    holding results is written to only with `resume` (continue its checkpoint) or `overwrite` (the old results are
    set aside and deleted once this run has finished, put back if it fails): run_folder.claim. Ctrl-C or SIGTERM (or
    `stop_after` generations, >= 1) stops after a checkpoint with `interrupt.Interrupted`; outside the evolution
    they stop at once (`interrupt`). Resuming a run that had finished rewrites nothing and returns its summary.
    `cache`: turn on the compilation cache the commands use (`compile_cache`: $MJX_KHEPERA_CACHE, else
    ~/.cache/mjx_khepera/jax), so the programs it compiles are kept on disk and an earlier run's are loaded; a
    setting of the whole process, which False leaves as it is."""
    if not isinstance(cfg, ExperimentConfig):
        hint = " (load a config file first: mjx_khepera.load_experiment(PATH))" if isinstance(cfg, (str, Path)) else ""
        got = f"{type(cfg).__name__} {cfg!r}"[:80]
        raise TypeError(f"run_experiment: cfg must be an ExperimentConfig{hint}, got {got}")
    if not isinstance(out, (str, Path)):
        raise TypeError(f"run_experiment: out must be a folder's path (str or Path), got {type(out).__name__}")
    for flag, value in (("resume", resume), ("progress", progress), ("overwrite", overwrite), ("cache", cache)):
        if not isinstance(value, (bool, np.bool_)):
            raise TypeError(f"run_experiment: {flag} must be True or False, got {type(value).__name__} {value!r}")
    whole = isinstance(stop_after, (int, np.integer)) and not isinstance(stop_after, bool)
    if stop_after is not None and not (whole and stop_after >= 1):
        raise ValueError(f"run_experiment: stop_after must be a whole number of generations >= 1, got {stop_after!r}")
    if cache:
        enable_compilation_cache()
    out = Path(out)
    budget.check_budget(run_plan(cfg))
    with stoppable(), run_folder.claim(out, cfg, resume, overwrite) as held:
        if held.finished:  # resumed after it had finished: its results as they are, nothing rewritten
            return result_files.read_summary(out / "summary.json")
        if progress:  # said once the folder is this run's, never before a refusal
            print(f"{cfg.name}: writing to {out}", file=sys.stderr, flush=True)
        return _experiment(cfg, out, held.resume, stop_after, Progress(cfg.optimiser.generations, progress))


def _experiment(cfg: ExperimentConfig, out: Path, resume: bool, stop_after: int | None, bar: Progress) -> Summary:
    start, made = time.perf_counter(), provenance()  # the code as it stands when the run starts
    write_json(out / "config.json", to_dict(cfg))
    compiles.listen()
    compiled_before = compiles.snapshot()
    plan = run_plan(cfg)
    model, settings = mjx_model(cfg.env), run_settings(plan)  # derived once, passed to each phase
    warming = precompile_tests(plan, model, settings)
    bar.warming = warming.is_alive  # the estimate knows the generations share the machine with this compile
    evolution, log_rows, timing, earlier_s = evolve_all(plan, settings, out, resume, stop_after, bar)
    population, objectives = run_population(evolution, algorithm_of(cfg).algorithm)
    final = (population, np.asarray(objectives))  # the run's population: NSGA-II's survivors, not its offspring
    controllers = assess.pareto_controllers(*final)
    t_tests = time.perf_counter()
    bar.phase("testing every final controller (the paper's Tables 4-8, under each reading)")
    warming.join()
    tested = assess.assess(assess.tests_key(plan), model, *final, settings, plan)
    timing["tests_s"] = time.perf_counter() - t_tests
    records.save_genomes(out / "genomes.npz", *final, controllers)
    csv_files.write_controllers(out / "controllers.csv", tested.controllers)
    summary = Summary(
        behaviour=cfg.behaviour,
        config=cfg,
        protocol=protocol(plan.seeds),
        evolution=records.evolution_section(plan.seeds, controllers, log_rows),
        results=tested.results,
        diverged_in_evolution=sum(r.diverged for r in log_rows),
        timing=Timing(
            **timing,
            total_s=time.perf_counter() - start + earlier_s,  # with the evolution's earlier sittings
            device=device_name(),
            compiles=compiles.since(compiled_before),
        ),  # fmt: skip
        provenance=Provenance(**made),
        validity=None,
    )
    bar.phase("writing report.md, the plots and summary.json")
    summary = dataclasses.replace(summary, validity=validity(summary))
    if cfg.sweep:
        summary = dataclasses.replace(summary, sweep=sweep_section(summary))
    report.write_report(out, summary, tested.paths)
    if signalled():  # a signal whose exception something on the way swallowed: the run stops all the same
        raise Interrupted(cfg.optimiser.generations, cfg.optimiser.generations, signum=signalled())
    result_files.write_summary(out / "summary.json", summary)  # last: a folder holding it holds a finished run
    return summary


def precompile_tests(plan: RunPlan, model, settings: RunSettings) -> threading.Thread:
    """Compile the tests' programs in a thread while the evolution runs (their batch's shape is known from the
    start: every final member is tested), so the tests start at once. A failure there is left to the tests
    themselves, which compile again and report it."""
    shapes = jax.eval_shape(lambda: init_evolution(plan, settings.algorithm).population)
    population = jax.tree.map(lambda s: np.zeros(s.shape, s.dtype), shapes)
    tests = assess.test_plan(plan)

    def compile_quietly() -> None:
        try:
            assess.precompile(model, population, settings, tests)
        except Exception:  # noqa: BLE001  (the tests' own call raises it where it matters)
            pass

    # Not a daemon: an interpreter that exits while XLA compiles in a daemon thread aborts (a library caller that
    # stops a run and exits); it waits for the compile instead. The commands exit at once after a fault.
    thread = threading.Thread(target=compile_quietly, name="precompile-tests")
    thread.start()
    return thread


def protocol(seeds: tuple[int, ...]) -> Protocol:
    """Which seeds made these results: "held-out" where every run's seed is one that chose nothing (seed >=
    HELD_OUT_FROM), else "selection" (the seeds model choices are made on)."""
    held_out = min(seeds) >= HELD_OUT_FROM
    return Protocol("held-out" if held_out else "selection", (0, HELD_OUT_FROM - 1), tuple(seeds))


def device_name() -> str:
    device = jax.devices()[0]
    return f"{device.platform}: {device.device_kind} x{jax.device_count()}"
