"""python -m mjx_khepera.ablation: the model choices side by side, from experiment folders (results/ablation.md).

Each folder is one `python -m mjx_khepera.run` output: a sweep (one compiled program, one row per variant: the
choice it changes and its value) or a single run (one row: the settings in which its config differs from the
first sweep's of the same behaviour, e.g. a wall model, which changes the compiled program). Per row: test
success over the repeats with a 95 % interval (percentile bootstrap over the repeats, which resamples whole runs,
since a run's episodes are not independent), the success of the other tested set (front or population), the
robustness averages, the global front's hidden units and the evolution's time.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from mjx_khepera.files import write_json, write_text
from mjx_khepera.reporting.tables import front_hidden_units, markdown_table, spread

BOOTSTRAP_DRAWS = 10_000
FAMILIES = ("start_positions", "obstacles", "moving_source")


def bootstrap_interval(values: list[float], seed: int = 0) -> tuple[float, float] | None:
    """95 % percentile bootstrap interval of the mean of `values` (resampled with replacement)."""
    a = np.asarray([v for v in values if v is not None], float)
    if a.size == 0:
        return None
    draws = np.random.default_rng(seed).choice(a, (BOOTSTRAP_DRAWS, a.size)).mean(-1)
    return float(np.percentile(draws, 2.5)), float(np.percentile(draws, 97.5))


def _flat(data: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in data.items():
        path = f"{prefix}{key}"
        out |= _flat(value, path + ".") if isinstance(value, dict) else {path: value}
    return out


def config_difference(config: dict, reference: dict) -> dict:
    """The leaf settings of `config` that differ from `reference` (names, seeds, sweeps and the validity checks,
    which judge a run but never change it, left out)."""
    ignore = ("name", "seed", "sweep", "devices", "validity")
    a, b = _flat(config), _flat(reference)
    return {k: v for k, v in a.items() if not k.startswith(ignore) and b.get(k) != v}


def row(summary: dict, runs: list[int], robustness: dict, choice: dict, source: str) -> dict:
    """One variant's statistics over its repeats `runs`."""
    tests = [summary["tests"]["trials"][r] for r in runs]
    other_key = next((k for k in summary if k.startswith("tests_")), None)
    other = [summary[other_key]["trials"][r]["success_rate"] for r in runs] if other_key else []
    rates = [t["success_rate"] for t in tests]
    return {
        "choice": choice,
        "source": source,
        "tested": summary["config"]["evaluation"]["test_controllers"],
        "repeats": len(runs),
        "success_rate": spread(rates),
        "success_interval_95": bootstrap_interval(rates),
        "episodes": sum(t["episodes"] for t in tests),
        "time_taken_s": spread([t["time_taken_s"] for t in tests]),
        "other_tested": other_key[len("tests_") :] if other_key else None,
        "other_success_rate": spread(other)["mean"] if other else None,
        "robustness_success": {
            f: spread([v["success_rate"] for v in robustness[f].values()])["mean"] for f in FAMILIES if f in robustness
        },
        "global_front_hidden": front_hidden_units([summary["evolution"]["runs"][r]["front"] for r in runs]),
        "evolution_s": summary["timing"]["evolution_s"],
        "device": summary["timing"]["device"],
    }


def rows_of(folder: Path, references: dict) -> list[dict]:
    """The rows of one experiment folder; `references` maps a behaviour to its first sweep's base config."""
    summary = json.loads((folder / "summary.json").read_text())
    config, repeats = summary["config"], summary["config"]["optimiser"]["repeats"]
    if summary.get("sweep"):
        references.setdefault(summary["behaviour"], config)
        return [
            row(summary, v["runs"], summary["robustness_by_variant"][i], v["overrides"], str(folder))
            for i, v in enumerate(summary["sweep"])
        ]
    choice = config_difference(config, references.get(summary["behaviour"], config))
    return [row(summary, list(range(repeats)), summary["robustness"], choice, str(folder))]


def _label(choice: dict) -> str:
    """The changed settings; a seed only where it is not 0 (the repeats of a seed study)."""
    shown = {k: v for k, v in choice.items() if k != "seed" or v != 0}
    return ", ".join(f"`{k.split('.', 1)[-1]}` = {json.dumps(v)}" for k, v in shown.items()) or "**base**"


def _pct(value) -> str:
    return "—" if value is None else f"{value:.1f}"


def markdown(behaviour: str, rows: list[dict]) -> str:
    header = [
        "choice (one change from the base)",
        "test success % (mean over repeats)",
        "95 % interval",
        "other tested set %",
        "robustness % (start / obstacles / moving)",
        "global front hidden units",
        "evolution s",
    ]
    table = []
    for r in rows:
        ci = r["success_interval_95"]
        rob = " / ".join(_pct(r["robustness_success"].get(f)) for f in FAMILIES)
        other = f"{_pct(r['other_success_rate'])} ({r['other_tested']})" if r["other_tested"] else "—"
        table.append(
            [
                _label(r["choice"]),
                _pct(r["success_rate"]["mean"]),
                "—" if ci is None else f"[{ci[0]:.1f}, {ci[1]:.1f}]",
                other,
                rob,
                ", ".join(map(str, r["global_front_hidden"])),
                f"{r['evolution_s']:.1f}",
            ]
        )
    tested = rows[0]["tested"] if rows else ""
    return f"## {behaviour} (tested: each run's {tested})\n\n" + markdown_table(header, table) + "\n"


def ablate(runs: list[str], out: str, notes: str | None = None) -> int:
    """The ablation tables of the experiment folders `runs`, written to `out` (Markdown) and its JSON."""
    missing = [f for f in runs if not (Path(f) / "summary.json").is_file()]
    if missing:
        print(f"error: no summary.json in {missing}", file=sys.stderr)
        return 2
    references, by_behaviour = {}, {}
    for folder in runs:
        behaviour = json.loads((Path(folder) / "summary.json").read_text())["behaviour"]
        by_behaviour.setdefault(behaviour, []).extend(rows_of(Path(folder), references))
    text = "\n".join(markdown(b, rows) for b, rows in by_behaviour.items())
    if notes:
        text = Path(notes).read_text().rstrip() + "\n\n" + text
    write_text(Path(out), text)
    write_json(Path(out).with_suffix(".json"), {"rows": by_behaviour})
    print(text)
    return 0
