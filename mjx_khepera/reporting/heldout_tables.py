"""python -m mjx_khepera.heldout: every table of the paper on held-out seeds, with 95 % intervals (results/heldout.md).

The runs of each behaviour (sweeps over seeds, or single runs, all on held-out seeds: `summary.json`'s
`protocol`) are pooled. For each reading of the tested set (front, paper, population) and each table row (Tables
4/5's average, Tables 6-8's environments): the mean over runs of each run's success rate, a percentile bootstrap
interval that resamples whole runs, the mean time taken, the episodes per run, and the paper's figure beside it.
Where a row falls short of the paper, `controllers.csv` says which controllers miss: success of the tested
controllers by their evolution fitness rank within their run and by their hidden units.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

from mjx_khepera.config import ConfigError
from mjx_khepera.config.experiment_config import with_defaults
from mjx_khepera.files import write_json, write_text
from mjx_khepera.reporting import published
from mjx_khepera.reporting.tables import bootstrap_interval, left_out_note, markdown_table, spread

FAMILIES = ("start_positions", "obstacles", "moving_source")
TITLES = {
    "tests": "Tables 4 / 5: the evolution environment",
    "start_positions": "Table 6: start poses",
    "obstacles": "Table 7: two obstacles",
    "moving_source": "Table 8: moving source",
}


def held_out_protocol(folder: str, summary: dict) -> None:
    """A folder may stand in a held-out table: its seeds held out, its readings, config and controllers.csv there.
    Its validity is judged where every table's is (`summaries.invalid_reasons`, the current rule): a run its
    checks reject is never pooled."""
    seeds = summary.get("protocol", {}).get("seeds")
    if seeds != "held-out":
        raise ConfigError(f"{folder}: its seeds are {seeds or 'unrecorded'}, not held-out")
    if "readings" not in summary or "config" not in summary or not (Path(folder) / "controllers.csv").is_file():
        raise ConfigError(f"{folder}: no readings, config or controllers.csv (made by an earlier version?)")
    with_defaults(summary["config"])  # a config this version cannot read is named here


def load_runs(folders: list[str]) -> dict[str, list[tuple[dict, list[dict]]]]:
    """(summary, controller rows) of each folder, by behaviour (each checked by `held_out_protocol` first)."""
    out: dict[str, list] = {}
    for folder in folders:
        summary = json.loads((Path(folder) / "summary.json").read_text(encoding="utf-8"))
        with open(Path(folder) / "controllers.csv", newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
        out.setdefault(summary["behaviour"], []).append((summary, rows))
    return out


def reading_rows(runs: list[tuple[dict, list[dict]]], reading: str) -> list[dict]:
    """One reading's table rows, pooled over every run of every folder."""
    trials = [t for s, _ in runs for t in s["readings"][reading]["trials"]]
    by_run = [r for s, _ in runs for r in s["readings"][reading]["robustness_by_run"]]
    behaviour = runs[0][0]["behaviour"]
    rows = [_row("tests", "average", trials, published.TESTS_AVERAGE.get(behaviour))]
    theirs = published.ROBUSTNESS if behaviour in published.ROBUSTNESS_BEHAVIOURS else {}
    for family in FAMILIES:
        names = list(dict.fromkeys(n for r in by_run for n in r.get(family, {})))
        for name in names:
            cells = [r[family][name] for r in by_run if name in r.get(family, {})]
            rows.append(_row(family, name, cells, theirs.get(family, {}).get(name)))
    return rows


def _row(family: str, name: str, cells: list[dict], theirs) -> dict:
    rates = [c["success_rate"] for c in cells if c["episodes"]]
    mean = spread(rates)["mean"]
    return {
        "family": family,
        "environment": name,
        "runs": len(rates),
        "success_rate": mean,
        "interval_95": bootstrap_interval(rates),
        "time_taken_s": spread([c["time_taken_s"] for c in cells if c["episodes"]])["mean"],
        "episodes_per_run": spread([c["episodes"] for c in cells])["mean"],
        "paper_success_rate": theirs[0] if theirs else None,
        "paper_time_taken_s": theirs[1] if theirs else None,
        "short_of_paper": bool(theirs and mean is not None and mean < theirs[0]),
    }


def misses(runs: list[tuple[dict, list[dict]]], reading: str) -> dict:
    """Which tested controllers miss, in the evolution environment: pooled success of the reading's controllers by
    fitness rank within their run (1 = the fittest) and by hidden units."""
    fittest, others = [], []
    for _, table in runs:
        for run in {r["run"] for r in table}:
            mine = sorted((r for r in table if r["run"] == run and r[f"in_{reading}"] == "1"),
                          key=lambda r: -float(r["fitness"]))  # fmt: skip
            fittest += mine[:1]
            others += mine[1:]
    tested = fittest + others
    hidden = sorted({int(r["hidden"]) for r in tested})
    return {
        "by_fitness_rank": {"fittest": _rate(fittest), "the others": _rate(others)},
        "by_hidden_units": {h: _rate([r for r in tested if int(r["hidden"]) == h]) for h in hidden},
    }


def _rate(group: list[dict]) -> dict:
    episodes = sum(int(r["tests_episodes"]) for r in group)
    successes = sum(int(r["tests_successes"]) for r in group)
    return {"controllers": len(group), "episodes": episodes,
            "success_rate": 100.0 * successes / episodes if episodes else None}  # fmt: skip


def _pct(value, digits: int = 1) -> str:
    return "—" if value is None else f"{value:.{digits}f}"


def markdown(behaviour: str, runs: list, readings: dict, ceiling: dict | None = None) -> str:
    seeds = sorted(s for summary, _ in runs for s in summary["protocol"]["run_seeds"])
    parts = [f"## {behaviour}: {len(seeds)} held-out repeats (seeds {_spans(seeds)})"]
    if ceiling:
        parts.append(ceiling_text(ceiling))
    for reading, body in readings.items():
        table = [
            [
                TITLES[r["family"]] if r["environment"] == "average" else f"{TITLES[r['family']]}, {r['environment']}",
                _pct(r["success_rate"]),
                "—" if r["interval_95"] is None else f"[{r['interval_95'][0]:.1f}, {r['interval_95'][1]:.1f}]",
                _pct(r["time_taken_s"]),
                _pct(r["episodes_per_run"]),
                _pct(r["paper_success_rate"], 2),
                _pct(r["paper_time_taken_s"], 2),
                "**short**" if r["short_of_paper"] else "",
            ]
            for r in body["rows"]
        ]
        header = ["row", "success % (mean over runs)", "95 % interval", "time taken s", "episodes per run",
                  "paper %", "paper s", ""]  # fmt: skip
        parts.append(f"### Reading: `{reading}`\n\n" + markdown_table(header, table))
        parts.append(_misses_text(body["misses"]))
    return "\n\n".join(parts) + "\n"


def ceiling_text(ceiling: dict) -> str:
    """The hand-wired ceiling beside the evolved figures: what a vehicle that homes in achieves in this model."""
    return (
        f"Hand-wired ceiling (the most successful of the task's Braitenberg vehicles, {ceiling['episodes']} episodes "
        f"of the evolution environment, this model): {ceiling['controller']}, success {_pct(ceiling['success_rate'])} "
        f"%, time taken {_pct(ceiling['time_s'])} s, fitness {ceiling['fitness']:.3f}."
    )


def _misses_text(m: dict) -> str:
    ranks = ", ".join(f"{k} {_pct(v['success_rate'])} % ({v['controllers']} controllers)"
                      for k, v in m["by_fitness_rank"].items())  # fmt: skip
    hidden = ", ".join(
        f"{h}: {_pct(v['success_rate'])} % ({v['controllers']})" for h, v in m["by_hidden_units"].items()
    )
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
    ceilings: dict[str, dict] | None = None,
) -> dict:
    """The held-out tables of `folders`, written to `out` (Markdown) and its JSON; returns the JSON's content.
    `left_out` (folder -> why) names the invalid runs left out; `ceilings` (behaviour -> `landscape.
    hand_wired_ceiling`) the hand-wired vehicles' figures put beside each behaviour's."""
    data, ceilings = {}, ceilings or {}
    for behaviour, runs in load_runs(folders).items():
        readings = runs[0][0]["readings"]
        data[behaviour] = {
            reading: {"rows": reading_rows(runs, reading), "misses": misses(runs, reading)} for reading in readings
        }
        data[behaviour]["_text"] = markdown(behaviour, runs, data[behaviour], ceilings.get(behaviour))
    text = "\n".join(d.pop("_text") for d in data.values()) + ("\n" + left_out_note(left_out) if left_out else "")
    if notes:
        text = Path(notes).read_text(encoding="utf-8").rstrip() + "\n\n" + text
    write_text(Path(out), text)
    write_json(Path(out).with_suffix(".json"), {**data, "left_out": left_out or {}, "hand_wired_ceiling": ceilings})
    return data


def shortfalls(data: dict) -> list[str]:
    """Rows under the paper's figure, as 'behaviour / reading / row' strings."""
    return [
        f"{b} / {reading} / {r['environment']}"
        for b, readings in data.items()
        for reading, body in readings.items()
        for r in body["rows"]
        if r["short_of_paper"]
    ]
