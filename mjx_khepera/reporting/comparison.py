"""python -m mjx_khepera.compare: PDE-EMO against the baselines, from the experiments' summary.json files.

One row per (behaviour, algorithm): test success rate (the run's headline reading of the tested set) with its 95 %
bootstrap interval over the repeats and the seeds it stands on (held-out or selection), time taken with its spread
over the repeats (mean, standard deviation, min-max), the hidden units of each repeat's fittest controller,
robustness averages, the hypervolume of each repeat's population after a quarter, half and all of its generations
(mean over the repeats, from generations.csv; every algorithm's on the same reference point, so at equal
evaluations they compare), the evaluations spent and the wall time. Writes a Markdown table (and JSON beside it).
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

from mjx_khepera.evolution.algorithms import ALGORITHMS
from mjx_khepera.files import write_json, write_text
from mjx_khepera.reporting.tables import (
    bootstrap_interval,
    front_hidden_units,
    left_out_note,
    markdown_table,
    spread,
)


def repeat_statistics(tests: list[dict], fronts: list[list[dict]]) -> dict:
    """Spread over repeats of the test success and time, and of each repeat's fittest controller."""
    fittest = [max(front, key=lambda p: p["fitness"]) for front in fronts if front]
    return {
        "success_rate": spread([t["success_rate"] for t in tests]),
        "time_taken_s": spread([t["time_taken_s"] for t in tests]),
        "fittest_hidden": spread([p["hidden"] for p in fittest]),
        "fittest_fitness": spread([p["fitness"] for p in fittest]),
    }


LEGACY_SETTINGS = ("es_sigma", "es_learning_rate", "hidden_weight")  # summaries written before optimiser.params


def row(summary: dict) -> dict:
    cfg, o = summary["config"], summary["config"]["optimiser"]
    fronts = [r["front"] for r in summary["evolution"]["runs"]]
    robustness = {
        family: spread([v["success_rate"] for v in table.values()])["mean"]
        for family, table in summary.get("robustness", {}).items()
    }
    rates = [t["success_rate"] for t in summary["tests"]["trials"]]
    return {
        "behaviour": summary["behaviour"],
        "algorithm": o["algorithm"],
        "reading": cfg["evaluation"]["test_controllers"],
        "seeds": summary.get("protocol", {}).get("seeds", "unrecorded"),
        "success_interval_95": bootstrap_interval(rates),
        **repeat_statistics(summary["tests"]["trials"], fronts),
        "global_front_hidden": [g["hidden"] for g in summary["evolution"]["global_front"]],
        "robustness_success": robustness,
        "evaluations": o["generations"] * o["population"] * o["repeats"] * o["episodes_per_evaluation"],
        "wall_s": summary["timing"]["total_s"],
        "evolution_s": summary["timing"]["evolution_s"],
        "device": summary["timing"]["device"],
        "settings": {k: o[k] for k in LEGACY_SETTINGS if k in o} | o.get("params", {}),
        "episode_s": cfg["env"]["sim"]["episode_s"],
    }


def hypervolume_at(folder: Path) -> dict[int, float]:
    """Mean over repeats of the population's hypervolume after a quarter, half and all of the run's generations
    (generations.csv; none without a log), by generation."""
    path = Path(folder) / "generations.csv"
    if not path.is_file():
        return {}
    with open(path, newline="", encoding="utf-8") as f:
        rows = [(int(r["generation"]), float(r["hypervolume"])) for r in csv.DictReader(f) if r["hypervolume"]]
    last = max((g for g, _ in rows), default=0)
    marks = sorted({max(1, last // 4), max(1, last // 2), last}) if last else []
    return {g: sum(v for h, v in rows if h == g) / sum(h == g for h, _ in rows) for g in marks}


def sweep_section(summary: dict, cfg) -> list[dict]:
    """One row per sweep variant: its overrides, its repeats, and their test and front statistics."""
    repeats, rows = cfg.optimiser.repeats, []
    for i, overrides in enumerate(cfg.sweep):
        runs = list(range(i * repeats, (i + 1) * repeats))
        tests = [summary["tests"]["trials"][r] for r in runs]
        fronts = [summary["evolution"]["runs"][r]["front"] for r in runs]
        rows.append(
            {
                "overrides": overrides,
                "runs": runs,
                **repeat_statistics(tests, fronts),
                "global_front_hidden": front_hidden_units(fronts),
            }
        )
    return rows


def sweep_markdown(rows: list[dict]) -> str:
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
        name = ", ".join(f"{k}={v}" for k, v in r["overrides"].items())
        table.append(
            [
                name,
                len(r["runs"]),
                _ms(r["success_rate"]),
                _ms(r["time_taken_s"]),
                _ms(r["fittest_hidden"]),
                _ms(r["fittest_fitness"], 3),
                ", ".join(map(str, r["global_front_hidden"])),
            ]
        )
    return markdown_table(header, table) + "\n"


def _ms(s: dict, digits: int = 1) -> str:
    if s["mean"] is None:
        return "—"
    return f"{s['mean']:.{digits}f} ± {s['sd']:.{digits}f} [{s['min']:.{digits}f}, {s['max']:.{digits}f}]"


def markdown(rows: list[dict]) -> str:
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
        rob = " / ".join(
            _num(r["robustness_success"].get(k)) for k in ("start_positions", "obstacles", "moving_source")
        )
        table.append(
            [
                r.get("run", ""),
                r["behaviour"],
                (ALGORITHMS[r["algorithm"]].label if r["algorithm"] in ALGORITHMS else r["algorithm"]),
                _ms(r["success_rate"]),
                _interval(r.get("success_interval_95")),
                f"{r.get('reading', '?')}, {r.get('seeds', '?')}",
                _ms(r["time_taken_s"]),
                _ms(r["fittest_hidden"]),
                ", ".join(map(str, r["global_front_hidden"])),
                rob,
                " / ".join(f"{v:.2f} ({g})" for g, v in r.get("hypervolume_at", {}).items()) or "—",
                r["evaluations"],
                f"{r['wall_s']:.0f} ({r['evolution_s']:.0f})",
                r["device"],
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
        summary = json.loads(path.read_text(encoding="utf-8"))
        rows.append({"run": str(folder), **row(summary), "hypervolume_at": hypervolume_at(folder)})
    rows.sort(key=lambda r: (r["behaviour"], r["algorithm"] != "pde", r["algorithm"]))
    text = markdown(rows) + left_out_note(left_out)
    if out is not None:
        write_text(out, text)
        write_json(Path(out).with_suffix(".json"), {"rows": rows, "left_out": left_out or {}})
    print(text)
    return 0
