"""A run's CSV files, typed: generations.csv (the generation log, which the checkpoint keeps too) and
controllers.csv (every final member's tests), each written and read here alone."""

from __future__ import annotations

import csv
import gzip
from collections.abc import Mapping
from pathlib import Path

from mjx_khepera._src.files import write_csv
from mjx_khepera._src.reporting.results import ControllerRow, GenerationRow

# --- generations.csv and the checkpoint's log --------------------------------------------------------------


def log_json(rows: list[GenerationRow]) -> list[dict]:
    """The generation log as plain data, a dict a row (generations.csv's columns; the checkpoint keeps these)."""
    return [_generation_json(row) for row in rows]


def log_from_json(data: list[Mapping]) -> list[GenerationRow]:
    return [_generation(row) for row in data]


def write_generations(path: str | Path, rows: list[GenerationRow]) -> Path:
    return write_csv(path, log_json(rows))


def generations_file(folder: str | Path) -> Path | None:
    """A run folder's generation log: generations.csv, or generations.csv.gz where a study kept it deflated
    (results/README.md); None without one."""
    for name in ("generations.csv", "generations.csv.gz"):
        if (Path(folder) / name).is_file():
            return Path(folder) / name
    return None


def read_generations(path: str | Path) -> list[GenerationRow]:
    """generations.csv's rows (an empty cell: no value); a .gz file is read deflated."""
    path = Path(path)
    opener = gzip.open if path.suffix == ".gz" else open
    with opener(path, "rt", newline="", encoding="utf-8") as f:
        return [_generation({k: _number(v) for k, v in row.items()}) for row in csv.DictReader(f)]


def _number(text: str) -> int | float | None:
    return None if text == "" else int(text) if text.lstrip("-").isdigit() else float(text)


def _generation_json(row: GenerationRow) -> dict:
    out = {"generation": row.generation, "run": row.run, "best_fitness": row.best_fitness}
    out |= {"front_size": row.front_size, "hypervolume": row.hypervolume, "diverged": row.diverged}
    out |= {"evaluations": row.evaluations, "vacant": row.vacant}
    return out | {f"best_h{h}": best for h, best in enumerate(row.best_by_hidden)}


def _generation(data: Mapping) -> GenerationRow:
    best = tuple(data[f"best_h{h}"] for h in range(sum(k.startswith("best_h") for k in data)))
    return GenerationRow(
        data["generation"], data["run"], data["best_fitness"], data["front_size"], data["hypervolume"],
        data["diverged"], best, data.get("evaluations"), data.get("vacant") or 0,
    )  # fmt: skip


# --- controllers.csv -------------------------------------------------------------------------------------------


def write_controllers(path: str | Path, rows: list[ControllerRow]) -> Path:
    return write_csv(path, [_controller_csv(row) for row in rows])


def read_controllers(path: str | Path) -> list[ControllerRow]:
    with open(path, newline="", encoding="utf-8") as f:
        return [_controller(row) for row in csv.DictReader(f)]


def _controller_csv(row: ControllerRow) -> dict:
    out = {"run": row.run, "member": row.member, "hidden": row.hidden, "fitness": row.fitness}
    out |= {f"in_{name}": int(held) for name, held in row.readings.items()}
    for family, episodes in row.episodes.items():
        out |= {f"{family}_episodes": episodes, f"{family}_successes": row.successes[family]}
    return out


def _controller(data: Mapping[str, str]) -> ControllerRow:
    families = [key.removesuffix("_episodes") for key in data if key.endswith("_episodes")]
    return ControllerRow(
        run=int(data["run"]),
        member=int(data["member"]),
        hidden=int(data["hidden"]),
        fitness=float(data["fitness"]) if data["fitness"] else None,
        readings={key.removeprefix("in_"): value == "1" for key, value in data.items() if key.startswith("in_")},
        episodes={family: int(data[f"{family}_episodes"]) for family in families},
        successes={family: int(data[f"{family}_successes"]) for family in families},
    )
