"""The benchmark's outputs: provenance (versions, CPU), settings, the Markdown table and the plot."""

from __future__ import annotations

import argparse
import math
import platform
from pathlib import Path

from mjx_khepera._src import cpu
from mjx_khepera._src.bench.parity_rows import Parity
from mjx_khepera._src.bench.result import (
    BACKENDS,
    CPU_BACKENDS,
    BenchResult,
    Crossover,
    ExperimentSize,
    GenerationRow,
    ModeProbe,
    Ratio,
    Row,
    Settings,
)
from mjx_khepera._src.config import EnvConfig
from mjx_khepera._src.files import write_png
from mjx_khepera._src.provenance import provenance


def versions() -> dict:
    """The versions and commit the benchmark ran with (mjx_khepera._src.provenance)."""
    made = provenance()
    return {**{k.replace("-", "_"): v for k, v in made["versions"].items()}, "git_commit": made["git_commit"]}


def cpu_name() -> str:
    try:
        lines = Path("/proc/cpuinfo").read_text(encoding="utf-8", errors="replace").splitlines()
        return next(line.split(":", 1)[1].strip() for line in lines if line.startswith("model name"))
    except (OSError, StopIteration):
        return platform.processor() or "unknown"


def settings(cfg: EnvConfig, sim: cpu.CpuSim | None, args: argparse.Namespace) -> Settings:
    s = cfg.sim
    return Settings(
        behaviour=cfg.task.behaviour,
        timestep_s=s.timestep,
        control_period_s=s.control_period,
        substeps=s.substeps,
        episode_s=s.episode_s,
        control_steps=s.num_control_steps,
        noise=s.noise,
        solver="Newton",
        solver_iterations=s.solver_iterations,
        ls_iterations_mjx=s.solver_ls_iterations,
        ls_iterations_cpu=int(sim.model.opt.ls_iterations) if sim is not None else None,
        scan_unroll=s.scan_unroll,
        obstacles=len(cfg.arena.obstacles),
        robot_step="one physics step (timestep_s) of one robot, sensing and control included",
        experiment=ExperimentSize(args.runs, args.members, args.trials, args.generations),
    )


def _fmt(value: float) -> str:
    """3 significant digits, with k / M for thousands and millions."""
    if value >= 999.5e3:
        return f"{value / 1e6:.3g} M"
    return f"{value / 1e3:.3g} k" if value >= 999.5 else f"{value:.3g}"


def log_ticks(values: list[float]) -> list[float]:
    """Labelled ticks for a log axis over `values`: 1, 2, 5 a decade (decades alone over a wide range; 1, 1.5, 2, 3,
    5, 7 over a narrow one), from the tick at or below the least value to the one at or above the greatest, so
    every point lies between two labels."""
    lo, hi = min(values), max(values)
    decades = range(math.floor(math.log10(lo)) - 1, math.ceil(math.log10(hi)) + 1)
    ticks: list[float] = []
    for steps in ((1, 1.5, 2, 3, 5, 7), (1, 2, 5), (1,)):
        grid = [m * 10.0**e for e in decades for m in steps]
        below, above = max(t for t in grid if t <= lo), min(t for t in grid if t >= hi)
        ticks = [t for t in grid if below <= t <= above]
        if len(ticks) <= 8:
            return ticks
    return ticks


def _count(value: float) -> str:
    """A whole number with thin spaces between thousands: 30 000."""
    return f"{int(round(value)):,}".replace(",", " ")


def backend_label(row: Row) -> str:
    """A row's backend in words: MJX on its device, XLA:CPU on its devices, the C twin in its mode."""
    if row.backend == "cpu":
        return f"C twin ({row.threads} {row.mode})"
    if row.backend == "xla_cpu":
        return f"XLA:CPU ({row.devices} device{'s' if row.devices > 1 else ''})"
    return f"MJX ({row.device or 'JAX default device'})"


def row_line(row: Row) -> str:
    """One throughput row as printed while the benchmark runs."""
    variant = f" [{row.variant}]" if row.variant is not None else ""
    scaled = f", timed on {row.episode_s:g} s episodes and scaled" if row.scaled else ""
    compile_s = f"; compile {row.compile_s:.1f} s" if row.backend != "cpu" else ""
    compile_s += f"; {row.kernels_per_step:g} kernels a control step" if row.kernels_per_step is not None else ""
    return (
        f"{backend_label(row)}{variant}, batch {_count(row.batch)}: {_fmt(row.steps_per_s)} robot-steps/s "
        f"({_fmt(row.robot_s_per_s)} robot-s/s); one episode of every world {row.run_s:.3g} s{scaled}"
        f"{compile_s}"
    )


def probe_line(probe: ModeProbe) -> str:
    """The C twin's mode probe, as printed."""
    setup = f"set up in {probe.setup_s:.1f} s"
    if probe.steps_per_s is None:
        return f"C twin mode {probe.mode} ({setup}; the only mode asked for, so not probed)"
    return (
        f"C twin mode probe, {probe.mode}: {_fmt(probe.steps_per_s)} robot-steps/s at batch "
        f"{_count(probe.batch)}, {probe.episode_s:g} s episodes ({setup})"
    )


def generation_line(name: str, g: GenerationRow) -> str:
    """One generation row, as printed."""
    return (
        f"one generation with {name}: {_count(g.batch)} episodes + a PDE step per run, {g.run_s:.3g} s "
        f"(compile {g.compile_s:.1f} s)"
    )


NAMES = {"mjx": "MJX", "xla_cpu": "XLA:CPU", "cpu": "C twin"}


def markdown(result: BenchResult) -> str:
    """The benchmark as Markdown: where it ran, the rows, the ratios, the crossover, the largest batch, the
    experiment and the parity."""
    s, v = result.settings, result.versions
    lines = [
        f"# Throughput: MJX on {result.device} ({result.platform}) against the best CPU code on "
        f"{result.cpu} ({result.cpu_count} cores)",
        "",
        f"jax {v['jax']}, jaxlib {v['jaxlib']}, mujoco {v['mujoco']}, mujoco-mjx {v['mujoco_mjx']}. "
        f"{s.behaviour}, timestep {s.timestep_s} s, control period {s.control_period_s} s, "
        f"{s.episode_s:g} s episodes, noise {'on' if s.noise else 'off'}, Newton {s.solver_iterations} "
        f"iteration(s), line search {s.ls_iterations_mjx} (MJX) / {s.ls_iterations_cpu} (C), "
        f"unroll {s.scan_unroll}. A robot-step: {s.robot_step}. MJX: the JAX rollout on JAX's default "
        "device. XLA:CPU: the same JAX program on the host's CPU, the batch split over one XLA:CPU device per core. "
        "C twin: mjx_khepera._src.cpu, MuJoCo C with sensors and network in numpy, one worker per core.",
        "",
        "| backend | variant | batch | robot-steps/s | robot-s/s | compile (s) | run (s) | episode measured (s) |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in result.main_rows + result.variant_rows:
        measured = f"{r.episode_s:g}" + (" (scaled)" if r.scaled else "")
        compile_s = "-" if r.backend == "cpu" else f"{r.compile_s:.1f}" + ("*" if r.compile_concurrent else "")
        lines.append(
            f"| {backend_label(r)} | {r.variant or ''} | {_count(r.batch)} | {_fmt(r.steps_per_s)} | "
            f"{_fmt(r.robot_s_per_s)} | {compile_s} | {r.run_s:.3g} | {measured} |"
        )
    probes = [p for p in result.cpu_mode_probe if p.steps_per_s is not None and math.isfinite(p.steps_per_s)]
    if len(probes) > 1:  # (files of older versions wrote NaN for a mode not probed)
        rates = ", ".join(f"{p.mode} {_fmt(p.steps_per_s)}" for p in probes)
        lines += [
            "",
            f"C twin mode probe (batch {_count(probes[0].batch)}, {probes[0].episode_s:g} s "
            f"episodes, robot-steps/s): {rates}; its rows use the fastest.",
        ]
    lines += [
        "",
        "Run: the median of the steady-state calls of one whole episode of every world (C twin: one call; "
        "'scaled': a shorter episode, its time scaled to the full one). * compiled concurrently with the other "
        "programs (wall time under contention, an upper bound; all compiles took "
        f"{result.compile.wall_s:.0f} s).",
    ]
    lines += ["", *_ratio_lines(result), "", *_largest_lines(result), ""]
    lines += _experiment_lines(result) + [""] + _parity_lines(result.parity)
    return "\n".join(lines) + "\n"


def _present(compared: list[Ratio]) -> list[str]:
    """The CPU backends some batch compares MJX with."""
    return [b for b in CPU_BACKENDS if any(b in r.over for r in compared)]


def _ratio_lines(result: BenchResult) -> list[str]:
    """MJX's rate over each CPU row and over the best, batch by batch, and the crossover in words."""
    compared = result.ratios
    present = _present(compared)
    lines = ["| batch | " + " | ".join(f"MJX / {NAMES[b]}" for b in present) + " | best CPU row | MJX / best CPU |"]
    lines.append("| ---: | " + "---: | " * len(present) + "--- | ---: |")
    for r in compared:
        cells = [f"{r.over[b]:.3g}" if b in r.over else "-" for b in present]
        lines.append(
            f"| {_count(r.batch)} | " + " | ".join(cells) + f" | {NAMES[r.best_cpu]} | {r.mjx_over_best_cpu:.3g} |"
        )
    return (lines if compared else ["No batch was measured on both MJX and a CPU row."]) + [
        "",
        crossover_sentence(result.crossover),
    ]


def crossover_sentence(c: Crossover) -> str:
    """Where MJX overtakes the best CPU row, in words that say what the measured batches show."""
    batches = ", ".join(_count(b) for b in c.batches)
    if c.verdict == "crossed":
        return f"Crossover (MJX as fast as the best CPU row): batch {_count(c.batch)}, interpolated log-log."
    if c.verdict == "mjx_faster_throughout":
        return f"Crossover: below the measured batches ({batches}): MJX is faster than the best CPU row at each."
    if c.verdict == "cpu_faster_throughout":
        return f"Crossover: above the measured batches ({batches}): the best CPU row is still faster than MJX at each."
    if c.verdict == "mixed":
        return f"Crossover: MJX leads at the smaller measured batches and trails at larger ones ({batches})."
    return "Crossover: not measured (no batch ran on both MJX and a CPU row)."


def _largest_lines(result: BenchResult) -> list[str]:
    rows = [r for r in result.main_rows if r.backend == "mjx"]
    if not rows:
        return ["MJX: not measured."]
    largest, peak = max(rows, key=lambda r: r.batch), max(rows, key=lambda r: r.steps_per_s)
    line = f"Largest MJX batch measured: {_count(largest.batch)}, {_fmt(largest.steps_per_s)} robot-steps/s"
    if peak is not largest:
        line += f"; the highest rate, {_fmt(peak.steps_per_s)}, at batch {_count(peak.batch)}"
    counted = [r for r in rows if r.kernels_per_step is not None]
    if not counted:
        return [line + "."]
    kernels = ", ".join(f"{r.kernels_per_step:g} at batch {_count(r.batch)}" for r in counted)
    return [line + ".", "", f"Kernels a control step (the compiled loop body of MJX's rollout): {kernels}."]


def _experiment_lines(result: BenchResult) -> list[str]:
    g, e = result.generation, result.paper_experiment_s
    lines = [f"One generation ({g.mjx.batch} episodes + a PDE step per run): MJX {g.mjx.run_s:.3g} s "
             f"(compile {g.mjx.compile_s:.1f} s)"]  # fmt: skip
    if g.cpu is not None:
        lines[-1] += f", with the C twin's rollout {g.cpu.run_s:.3g} s"
    lines.append(f"One whole experiment ({e.work}), {e.method}: MJX {e.mjx:.1f} s")
    if e.cpu is not None:
        lines[-1] += f", with the C twin {e.cpu:.1f} s (estimated: generations x one generation)"
    return [line + "." for line in lines]


def _parity_lines(p: Parity | None) -> list[str]:
    if p is None:
        return ["Parity: not measured (--skip-cpu)."]
    t, e = p.paired.trajectory, p.paired.episodes
    lines = [
        f"Parity, noise off, {e.episodes} episodes of {p.paired.episode_s:g} s: paths before the first "
        f"contact within {t.contact_free_max_position_m:.2g} m and {t.contact_free_max_heading_rad:.2g} rad "
        f"({t.poses_compared} poses; whole paths within {t.whole_max_position_m:.2g} m); fitness within "
        f"{e.fitness_max_abs_diff:.2g} (mean {e.fitness_mean.mjx:.4g} vs {e.fitness_mean.cpu:.4g}); "
        f"success {e.success_rate.mjx:.3g} vs {e.success_rate.cpu:.3g}, same outcome in "
        f"{100 * e.success_agreement:.0f}% of episodes.",
    ]
    d = p.distribution
    if d:
        lines.append(
            f"Noise on, batch {d.batch}: fitness mean {d.fitness_mean.mjx:.4g} vs "
            f"{d.fitness_mean.cpu:.4g}, KS p = {d.fitness_ks_p:.3g}; success {d.success_rate.mjx:.3g}"
            f" vs {d.success_rate.cpu:.3g}, z-test p = {d.success_z_p:.3g}."
        )
    return lines


STYLES = {"mjx": ("o", "-"), "xla_cpu": ("s", "--"), "cpu": ("^", ":")}


def plot(result: BenchResult, path: Path) -> None:
    """Left: robot-steps/s against batch, log-log, one line per backend (every measured point; hollow where the
    episode was scaled), variants as crosses counted in steps of the main settings' timestep (robot time
    simulated, so that a longer timestep shows its real gain). Right: MJX's rate over each CPU row's. Ticks at
    the measured batches, in plain numbers."""
    from matplotlib.figure import Figure  # noqa: PLC0415 (matplotlib only when plotting)
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullLocator  # noqa: PLC0415

    fig = Figure(figsize=(11.0, 4.4), layout="constrained")
    left, right = fig.subplots(1, 2)
    main = result.main_rows
    for n, backend in enumerate(BACKENDS):
        rows = sorted((r for r in main if r.backend == backend), key=lambda r: r.batch)
        if not rows:
            continue
        marker, line = STYLES[backend]
        left.plot([r.batch for r in rows], [r.steps_per_s for r in rows], marker + line, color=f"C{n}",
                  markersize=7, label=backend_label(rows[0]))  # fmt: skip
        scaled = [(r.batch, r.steps_per_s) for r in rows if r.scaled]
        if scaled:
            left.plot(*zip(*scaled), marker, color=f"C{n}", markerfacecolor="white", markersize=7, zorder=3)
    variants = result.variant_rows
    names = list(dict.fromkeys(r.variant for r in variants))
    for r in variants:  # in robot time, so that a longer timestep compares
        first = r.batch == min(v.batch for v in variants if v.variant == r.variant)
        rate = r.robot_s_per_s / result.settings.timestep_s
        label = f"MJX {r.variant}" if first else None
        left.plot(r.batch, rate, "x", color=f"C{3 + names.index(r.variant)}", label=label)
    if any(r.scaled for r in main):
        left.plot([], [], "o", color="0.4", markerfacecolor="white", label="hollow: a shorter episode, scaled")
    left.set(xscale="log", yscale="log", xlabel="batch (episodes at once)", ylabel="robot-steps / s")
    left.set_title(
        f"{result.settings.behaviour}, {result.settings.episode_s:g} s episodes, {result.cpu_count}-core host",
        fontsize=10,
    )
    left.legend(fontsize=8)
    compared = result.ratios
    for b in _present(compared):
        points = [(r.batch, r.over[b]) for r in compared if b in r.over]
        marker, line = STYLES[b]
        right.plot(*zip(*points), marker + line, color="C1" if b == "xla_cpu" else "C2", label=f"MJX / {NAMES[b]}")
    right.axhline(1.0, color="0.5", linewidth=0.8)
    right.set(xscale="log", yscale="log", xlabel="batch (episodes at once)", ylabel="MJX's rate / the CPU row's")
    right.set_title(crossover_sentence(result.crossover).replace(": ", ":\n", 1), fontsize=9, wrap=True)
    if compared:
        right.legend(fontsize=8)
    batches = sorted({r.batch for r in result.rows})
    for ax in (left, right):
        _label_log_y(ax)
        ax.xaxis.set_major_locator(FixedLocator(batches))
        ax.xaxis.set_minor_locator(NullLocator())
        ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _: _count(x)))
        rate = ax is left  # bound now: a lambda would see the loop's last axes
        ax.yaxis.set_major_formatter(FuncFormatter(lambda y, _, rate=rate: _fmt(y) if rate else f"{y:g}"))
        ax.yaxis.set_minor_formatter(FuncFormatter(lambda y, _: ""))
        ax.grid(True, which="both", alpha=0.3)
    write_png(path, fig)


def _label_log_y(ax) -> None:
    """Enough labelled ticks on a log y axis to read every plotted point (matplotlib's labels only decades, which a
    narrow range may hold one of, or none), the limits just outside the outer ticks."""
    from matplotlib.ticker import FixedLocator  # noqa: PLC0415

    values = [y for line in ax.get_lines() for y in line.get_ydata() if y > 0]
    if not values:
        return
    ticks = log_ticks(values)
    ax.yaxis.set_major_locator(FixedLocator(ticks))
    ax.set_ylim(ticks[0] / 1.08, ticks[-1] * 1.08)
