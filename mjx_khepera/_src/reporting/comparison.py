"""mjx-khepera compare: PDE-EMO against the baselines, from the experiments' summary.json files.

One row per (behaviour, algorithm): test success rate (the run's headline reading of the tested set) with its 95 %
bootstrap interval over the repeats and the seeds it stands on (held-out or selection), time taken with its spread
over the repeats (mean, standard deviation, min-max), the hidden units of each repeat's fittest controller,
robustness averages, the hypervolume of each repeat's population after a quarter, half and all of its generations
(mean over the repeats, from generations.csv; every algorithm's on the same reference point, so at equal
evaluations they compare), the evaluations spent and the wall time. Writes a Markdown table (and JSON beside it).
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from mjx_khepera._src.evolution.algorithms import ALGORITHMS
from mjx_khepera._src.files import clean, write_table
from mjx_khepera._src.reporting.csv_files import generations_file, read_generations
from mjx_khepera._src.reporting.result_files import read_summary
from mjx_khepera._src.reporting.results import FrontMember, GenerationRow, RunRate, Spread, Summary, SweepRow
from mjx_khepera._src.reporting.tables import (
    bootstrap_interval,
    front_hidden_units,
    left_out_note,
    markdown_table,
    spread,
)


@dataclasses.dataclass(frozen=True)
class RepeatStatistics:
    """Spread over repeats of the test success and time, and of each repeat's fittest controller."""

    success_rate: Spread
    time_taken_s: Spread
    fittest_hidden: Spread
    fittest_fitness: Spread


def repeat_statistics(tests: tuple[RunRate, ...], fronts: list[tuple[FrontMember, ...]]) -> RepeatStatistics:
    fittest = [max(front, key=lambda p: p.fitness) for front in fronts if front]
    return RepeatStatistics(
        spread([t.rate.success_rate for t in tests]),
        spread([t.rate.time_taken_s for t in tests]),
        spread([p.hidden for p in fittest]),
        spread([p.fitness for p in fittest]),
    )


@dataclasses.dataclass(frozen=True)
class Row:
    """One run's line of the comparison (comparison.json holds these fields in this order)."""

    run: str
    behaviour: str
    algorithm: str
    reading: str
    seeds: str
    success_interval_95: tuple[float, float] | None
    success_rate: Spread
    time_taken_s: Spread
    fittest_hidden: Spread
    fittest_fitness: Spread
    global_front_hidden: tuple[int, ...]
    robustness_success: Mapping[str, float | None]
    evaluations: int
    wall_s: float
    evolution_s: float
    device: str
    settings: Mapping[str, Any]
    episode_s: float
    hypervolume_at: Mapping[int, float]


def row(
    summary: Summary, folder: str = "", hypervolume: Mapping[int, float] | None = None, evaluations: int | None = None
) -> Row:
    """The comparison row of one experiment; `evaluations`: the episodes its evolution evaluated
    (`evaluations_spent`), where its log says (otherwise generations x population x repeats x episodes)."""
    o = summary.config.optimiser
    fronts = [r.front for r in summary.evolution.runs]
    robustness = {
        family: spread([v.success_rate for v in table.values()]).mean for family, table in summary.robustness.items()
    }
    trials = summary.tests.trials
    return Row(
        run=str(folder),
        behaviour=summary.behaviour,
        algorithm=o.algorithm,
        reading=summary.reading,
        seeds=summary.protocol.seeds if summary.protocol is not None else "unrecorded",
        success_interval_95=bootstrap_interval([t.rate.success_rate for t in trials]),
        **_statistics(repeat_statistics(trials, fronts)),
        global_front_hidden=tuple(g.hidden for g in summary.evolution.global_front),
        robustness_success=robustness,
        evaluations=evaluations or o.generations * o.population * o.repeats * o.episodes_per_evaluation,
        wall_s=summary.timing.total_s,
        evolution_s=summary.timing.evolution_s,
        device=summary.timing.device,
        settings=dict(o.params),
        episode_s=summary.config.env.sim.episode_s,
        hypervolume_at=hypervolume or {},
    )


def _statistics(stats: RepeatStatistics) -> dict[str, Spread]:
    return {f.name: getattr(stats, f.name) for f in dataclasses.fields(stats)}


def generation_log(folder: Path) -> list[GenerationRow]:
    """A run folder's generation log (generations.csv, or its deflated form), read once for every figure of a
    comparison row; empty without one."""
    path = generations_file(folder)
    return read_generations(path) if path is not None else []


def hypervolume_at(log: list[GenerationRow]) -> dict[int, float]:
    """Mean over repeats of the population's hypervolume after a quarter, half and all of the run's generations
    (its `generation_log`; none without one), by generation."""
    rows = [(r.generation, r.hypervolume) for r in log if r.hypervolume is not None]
    last = max((g for g, _ in rows), default=0)
    marks = sorted({max(1, last // 4), max(1, last // 2), last}) if last else []
    return {g: sum(v for h, v in rows if h == g) / sum(h == g for h, _ in rows) for g in marks}


def evaluations_spent(log: list[GenerationRow], episodes_per_evaluation: int) -> int | None:
    """The episodes a run's evolution evaluated, from its `generation_log`: every repeat's controllers evaluated
    each generation (PDE's acceptance `dominates` scores up to `max_rounds` children a slot besides the members)
    times the episodes of one evaluation; None for a log without that column (or no log)."""
    counts = [r.evaluations for r in log]
    if not counts or any(c is None for c in counts):
        return None
    return int(sum(counts)) * episodes_per_evaluation


def sweep_section(summary: Summary) -> tuple[SweepRow, ...]:
    """One row per sweep variant: its overrides, its repeats, and their test and front statistics."""
    cfg = summary.config
    repeats, rows = cfg.optimiser.repeats, []
    for i, overrides in enumerate(cfg.sweep):
        runs = tuple(range(i * repeats, (i + 1) * repeats))
        tests = tuple(summary.tests.trials[r] for r in runs)
        fronts = [summary.evolution.runs[r].front for r in runs]
        statistics = _statistics(repeat_statistics(tests, fronts))
        front = tuple(front_hidden_units(fronts))
        rows.append(SweepRow(clean(dict(overrides)), runs, **statistics, global_front_hidden=front))
    return tuple(rows)


def sweep_markdown(rows: tuple[SweepRow, ...]) -> str:
    header = [
        "variant",
        "repeats",
        "test success %",
        "time taken s",
        "fittest's hidden units",
        "fittest's fitness",
        "front hidden units",
    ]
    table = []
    for r in rows:
        name = ", ".join(f"{k}={v}" for k, v in r.overrides.items())
        table.append(
            [
                name,
                len(r.runs),
                _ms(r.success_rate),
                _ms(r.time_taken_s),
                _ms(r.fittest_hidden),
                _ms(r.fittest_fitness, 3),
                ", ".join(map(str, r.global_front_hidden)),
            ]
        )
    return markdown_table(header, table) + "\n"


def _ms(s: Spread, digits: int = 1) -> str:
    if s.mean is None:
        return "—"
    return f"{s.mean:.{digits}f} ± {s.sd:.{digits}f} [{s.min:.{digits}f}, {s.max:.{digits}f}]"


def markdown(rows: list[Row]) -> str:
    header = [
        "run",
        "behaviour",
        "algorithm",
        "test success % (mean ± sd [min, max] over repeats)",
        "95 % interval",
        "tested set, seeds",
        "time taken s",
        "hidden units of each repeat's fittest",
        "global front hidden units",
        "robustness success % (start / obstacles / moving)",
        "hypervolume at 1/4, 1/2, all of the generations",
        "evaluations",
        "wall s (evolution s)",
        "device",
    ]
    table = []
    for r in rows:
        rob = " / ".join(_num(r.robustness_success.get(k)) for k in ("start_positions", "obstacles", "moving_source"))
        table.append(
            [
                r.run,
                r.behaviour,
                (ALGORITHMS[r.algorithm].label if r.algorithm in ALGORITHMS else r.algorithm),
                _ms(r.success_rate),
                _interval(r.success_interval_95),
                f"{r.reading}, {r.seeds}",
                _ms(r.time_taken_s),
                _ms(r.fittest_hidden),
                ", ".join(map(str, r.global_front_hidden)),
                rob,
                " / ".join(f"{v:.2f} ({g})" for g, v in r.hypervolume_at.items()) or "—",
                r.evaluations,
                f"{r.wall_s:.0f} ({r.evolution_s:.0f})",
                r.device,
            ]
        )
    return markdown_table(header, table) + "\n"


def _interval(ci) -> str:
    return "—" if ci is None else f"[{ci[0]:.1f}, {ci[1]:.1f}]"


def _num(value) -> str:
    return "—" if value is None else f"{value:.1f}"


def compare(runs: list[str], out: str | None, left_out: dict[str, str] | None = None) -> int:
    """The comparison table of the experiment folders `runs`, printed, and written to `out` (Markdown) and its JSON
    unless `out` is None; `left_out` (folder -> why) names the invalid runs left out."""
    rows = []
    for folder in runs:
        path = Path(folder) / "summary.json"
        if not path.is_file():
            print(f"error: {path} not found", file=sys.stderr)
            return 2
        summary, log = read_summary(path), generation_log(Path(folder))
        spent = evaluations_spent(log, summary.config.optimiser.episodes_per_evaluation)
        rows.append(row(summary, str(folder), hypervolume_at(log), spent))
    rows.sort(key=lambda r: (r.behaviour, r.algorithm != "pde", r.algorithm))
    text = markdown(rows) + left_out_note(left_out)
    if out is not None:
        write_table(out, text, {"rows": [dataclasses.asdict(r) for r in rows], "left_out": left_out or {}})
    print(text)
    return 0
