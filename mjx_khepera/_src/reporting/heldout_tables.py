"""mjx-khepera heldout: every table of the paper on held-out seeds, with 95 % intervals (results/heldout.md).

The runs of each behaviour (sweeps over seeds, or single runs, all on held-out seeds: `summary.json`'s
`protocol`) are pooled. For each reading of the tested set (front, paper, population) and each table row (Tables
4/5's average, Tables 6-8's environments): the mean over runs of each run's success rate, a percentile bootstrap
interval that resamples whole runs, the mean time taken, the episodes per run, and the paper's figure beside it.
Where a row falls short of the paper, `controllers.csv` says which controllers miss: success of the tested
controllers by their evolution fitness rank within their run and by their hidden units.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from mjx_khepera._src.config import ConfigError
from mjx_khepera._src.files import write_table
from mjx_khepera._src.reporting import published
from mjx_khepera._src.reporting.csv_files import read_controllers
from mjx_khepera._src.reporting.landscape_results import HandWiredCeiling, as_json
from mjx_khepera._src.reporting.result_files import read_summary
from mjx_khepera._src.reporting.results import TESTS, ControllerRow, Rate, Summary
from mjx_khepera._src.reporting.tables import bootstrap_interval, left_out_note, markdown_table, spread

FAMILIES = ("start_positions", "obstacles", "moving_source")
TITLES = {
    "tests": "Tables 4 / 5: the evolution environment",
    "start_positions": "Table 6: start poses",
    "obstacles": "Table 7: two obstacles",
    "moving_source": "Table 8: moving source",
}


def held_out_protocol(folder: str, summary: Summary) -> None:
    """A folder may stand in a held-out table: its seeds held out, its readings, config and controllers.csv there.
    Its validity is judged where every table's is (`summaries.invalid_reasons`, the current rule): a run its
    checks reject is never pooled."""
    seeds = summary.protocol.seeds if summary.protocol is not None else None
    if seeds != "held-out":
        raise ConfigError(f"{folder}: its seeds are {seeds or 'unrecorded'}, not held-out")
    if not summary.readings or not (Path(folder) / "controllers.csv").is_file():
        raise ConfigError(f"{folder}: no readings, config or controllers.csv (made by an earlier version?)")


Run = tuple[Summary, list[ControllerRow]]  # a folder's summary and controllers.csv


def load_runs(folders: list[str]) -> dict[str, list[Run]]:
    """(summary, controller rows) of each folder, by behaviour (each checked by `held_out_protocol` first)."""
    out: dict[str, list] = {}
    for folder in folders:
        summary = read_summary(Path(folder) / "summary.json")
        out.setdefault(summary.behaviour, []).append((summary, read_controllers(Path(folder) / "controllers.csv")))
    return out


@dataclasses.dataclass(frozen=True)
class Row:
    """One table row, pooled over runs (heldout.json holds these fields in this order)."""

    family: str
    environment: str
    runs: int
    success_rate: float | None
    interval_95: tuple[float, float] | None
    time_taken_s: float | None
    episodes_per_run: float | None
    paper_success_rate: float | None
    paper_time_taken_s: float | None
    short_of_paper: bool


def reading_rows(runs: list[Run], reading: str) -> list[Row]:
    """One reading's table rows, pooled over every run of every folder."""
    trials = [t.rate for s, _ in runs for t in s.readings[reading].trials]
    by_run = [r for s, _ in runs for r in s.readings[reading].robustness_by_run]
    behaviour = runs[0][0].behaviour
    rows = [_row("tests", "average", trials, published.TESTS_AVERAGE.get(behaviour))]
    theirs = published.ROBUSTNESS if behaviour in published.ROBUSTNESS_BEHAVIOURS else {}
    for family in FAMILIES:
        names = list(dict.fromkeys(n for r in by_run for n in r.get(family, {})))
        for name in names:
            cells = [r[family][name] for r in by_run if name in r.get(family, {})]
            rows.append(_row(family, name, cells, theirs.get(family, {}).get(name)))
    return rows


def _row(family: str, name: str, cells: list[Rate], theirs) -> Row:
    rates = [c.success_rate for c in cells if c.episodes]
    mean = spread(rates).mean
    return Row(
        family=family,
        environment=name,
        runs=len(rates),
        success_rate=mean,
        interval_95=bootstrap_interval(rates),
        time_taken_s=spread([c.time_taken_s for c in cells if c.episodes]).mean,
        episodes_per_run=spread([c.episodes for c in cells]).mean,
        paper_success_rate=theirs[0] if theirs else None,
        paper_time_taken_s=theirs[1] if theirs else None,
        short_of_paper=bool(theirs and mean is not None and mean < theirs[0]),
    )


@dataclasses.dataclass(frozen=True)
class Group:
    """Tested controllers pooled: how many, their episodes in the evolution environment, their success there."""

    controllers: int
    episodes: int
    success_rate: float | None


@dataclasses.dataclass(frozen=True)
class Misses:
    """Which tested controllers miss: success by fitness rank within the run ("fittest", "the others") and by
    hidden units."""

    by_fitness_rank: dict[str, Group]
    by_hidden_units: dict[int, Group]


def misses(runs: list[Run], reading: str) -> Misses:
    """Which tested controllers miss, in the evolution environment: pooled success of the reading's controllers by
    fitness rank within their run (1 = the fittest) and by hidden units."""
    fittest, others = [], []
    for _, table in runs:
        for run in {r.run for r in table}:
            mine = sorted((r for r in table if r.run == run and r.readings[reading]), key=lambda r: -r.fitness)
            fittest += mine[:1]
            others += mine[1:]
    tested = fittest + others
    hidden = sorted({r.hidden for r in tested})
    return Misses(
        by_fitness_rank={"fittest": _group(fittest), "the others": _group(others)},
        by_hidden_units={h: _group([r for r in tested if r.hidden == h]) for h in hidden},
    )


@dataclasses.dataclass(frozen=True)
class ReadingTables:
    """One reading's held-out tables: its rows, and which controllers miss."""

    rows: list[Row]
    misses: Misses


def _group(members: list[ControllerRow]) -> Group:
    episodes = sum(r.episodes[TESTS] for r in members)
    successes = sum(r.successes[TESTS] for r in members)
    return Group(len(members), episodes, 100.0 * successes / episodes if episodes else None)


def _pct(value, digits: int = 1) -> str:
    return "—" if value is None else f"{value:.{digits}f}"


def markdown(behaviour: str, runs: list, readings: dict, ceiling: HandWiredCeiling | None = None) -> str:
    seeds = sorted(s for summary, _ in runs for s in summary.protocol.run_seeds)
    parts = [f"## {behaviour}: {len(seeds)} held-out repeats (seeds {_spans(seeds)})"]
    if ceiling:
        parts.append(ceiling_text(ceiling))
    for reading, body in readings.items():
        table = [
            [
                TITLES[r.family] if r.environment == "average" else f"{TITLES[r.family]}, {r.environment}",
                _pct(r.success_rate),
                "—" if r.interval_95 is None else f"[{r.interval_95[0]:.1f}, {r.interval_95[1]:.1f}]",
                _pct(r.time_taken_s),
                _pct(r.episodes_per_run),
                _pct(r.paper_success_rate, 2),
                _pct(r.paper_time_taken_s, 2),
                "**short**" if r.short_of_paper else "",
            ]
            for r in body.rows
        ]
        header = ["row", "success % (mean over runs)", "95 % interval", "time taken s", "episodes per run",
                  "paper %", "paper s", ""]  # fmt: skip
        parts.append(f"### Reading: `{reading}`\n\n" + markdown_table(header, table))
        parts.append(_misses_text(body.misses))
    return "\n\n".join(parts) + "\n"


def ceiling_text(c: HandWiredCeiling) -> str:
    """The hand-wired ceiling beside the evolved figures (`landscape.hand_wired_ceiling`): what a vehicle that
    homes in achieves in this model."""
    return (
        f"Hand-wired ceiling (the most successful of the task's Braitenberg vehicles, {c.episodes} episodes "
        f"of the evolution environment, this model): {c.controller}, success {_pct(c.success_rate)} "
        f"%, time taken {_pct(c.time_s)} s, fitness {c.fitness:.3f}."
    )


def _misses_text(m: Misses) -> str:
    ranks = ", ".join(f"{k} {_pct(v.success_rate)} % ({v.controllers} controllers)"
                      for k, v in m.by_fitness_rank.items())  # fmt: skip
    hidden = ", ".join(f"{h}: {_pct(v.success_rate)} % ({v.controllers})" for h, v in m.by_hidden_units.items())
    return f"Success in the evolution environment by fitness rank within the run: {ranks}. By hidden units: {hidden}."


def _spans(seeds: list[int]) -> str:
    """1000, 1001, ..., 1009, 2000 -> "1000-1009, 2000"."""
    spans, start = [], seeds[0]
    for a, b in zip(seeds, seeds[1:] + [None]):
        if b != a + 1:
            spans.append(f"{start}-{a}" if a != start else str(a))
            start = b
    return ", ".join(spans)


def heldout(
    folders: list[str],
    out: str,
    notes: str | None = None,
    left_out: dict[str, str] | None = None,
    ceilings: dict[str, HandWiredCeiling] | None = None,
) -> dict[str, dict[str, ReadingTables]]:
    """The held-out tables of `folders` (behaviour -> reading -> its tables), written to `out` (Markdown) and its
    JSON. `left_out` (folder -> why) names the invalid runs left out; `ceilings` (behaviour -> `landscape.
    hand_wired_ceiling`) the hand-wired vehicles' figures put beside each behaviour's."""
    data, texts, ceilings = {}, [], ceilings or {}
    for behaviour, runs in load_runs(folders).items():
        data[behaviour] = {r: ReadingTables(reading_rows(runs, r), misses(runs, r)) for r in runs[0][0].readings}
        texts.append(markdown(behaviour, runs, data[behaviour], ceilings.get(behaviour)))
    text = "\n".join(texts) + ("\n" + left_out_note(left_out) if left_out else "")
    if notes:
        text = Path(notes).read_text(encoding="utf-8").rstrip() + "\n\n" + text
    tables = {b: {r: dataclasses.asdict(t) for r, t in readings.items()} for b, readings in data.items()}
    ceiling_data = {b: as_json(c) for b, c in ceilings.items()}
    write_table(Path(out), text, {**tables, "left_out": left_out or {}, "hand_wired_ceiling": ceiling_data})
    return data


def shortfalls(data: dict[str, dict[str, ReadingTables]]) -> list[str]:
    """Rows under the paper's figure, as 'behaviour / reading / row' strings."""
    return [
        f"{b} / {reading} / {r.environment}"
        for b, readings in data.items()
        for reading, body in readings.items()
        for r in body.rows
        if r.short_of_paper
    ]
