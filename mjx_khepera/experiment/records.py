"""Results on disk: the per-generation log (CSV), the evolved genomes (npz), the evolution section of summary.json.

Written through `mjx_khepera.files` (atomic; JSON has no NaN: a value that does not exist, such as the time of a
failure or a diverged member's fitness, is null).
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import jax
import numpy as np

import pde
from mjx_khepera.experiment.assess import Controllers
from mjx_khepera.files import write_npz, write_text


def generation_rows(generation: int, objectives: np.ndarray, history: pde.RunHistory, num_hidden: int) -> list[dict]:
    """One log row per repeat: best fitness per hidden-unit count, front size, hypervolume, diverged members."""
    rows = []
    for run, obj in enumerate(np.asarray(objectives)):
        fitness, hidden = -obj[:, 0], obj[:, 1].astype(int)
        row = {
            "generation": generation,
            "run": run + 1,  # runs count from 1 in every file and report
            "best_fitness": float(np.nanmax(fitness)) if np.isfinite(fitness).any() else None,
            "front_size": int(np.asarray(history.front_size)[run]),
            "hypervolume": float(np.asarray(history.hypervolume)[run]),
            "diverged": int(np.isnan(fitness).sum()),
        }
        for h in range(num_hidden + 1):
            picked = fitness[(hidden == h) & np.isfinite(fitness)]
            row[f"best_h{h}"] = float(picked.max()) if picked.size else None
        rows.append(row)
    return rows


def write_csv(path: Path, rows: list[dict]) -> None:
    buffer = io.StringIO()
    if rows:
        writer = csv.DictWriter(buffer, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows([{k: ("" if v is None else v) for k, v in r.items()} for r in rows])
    write_text(path, buffer.getvalue())


def save_genomes(path: Path, population: pde.MaskedNetwork, objectives, controllers: Controllers) -> None:
    """Every repeat's final population and objectives, and which members are its Pareto controllers, so any
    controller can be reloaded (`load_genome`) and replayed."""
    arrays = {f"population_{k}": np.asarray(v) for k, v in population._asdict().items()}
    arrays |= {"objectives": np.asarray(objectives), "pareto_run": controllers.run, "pareto_member": controllers.member}
    write_npz(path, arrays)


def load_genome(path: str | Path, run: int, member: int) -> pde.MaskedNetwork:
    """One evolved controller from genomes.npz: run counted from 1 (as in summary.json), member from 0."""
    with np.load(path) as f:
        return pde.MaskedNetwork(
            *(jax.numpy.asarray(f[f"population_{k}"][run - 1, member]) for k in pde.MaskedNetwork._fields)
        )


def evolution_section(seeds: list[int], controllers: Controllers, log_rows: list[dict]) -> dict:
    """Each run's final front and hypervolume by generation, and the global front over all runs."""
    runs = []
    for r, seed in enumerate(seeds):
        mine = np.nonzero(controllers.run == r)[0]
        order = mine[np.argsort(controllers.hidden[mine])]
        runs.append(
            {
                "seed": seed,
                "front": [
                    {
                        "fitness": controllers.fitness[i],
                        "hidden": int(controllers.hidden[i]),
                        "member": int(controllers.member[i]),
                    }
                    for i in order
                ],
                "hypervolume": [row["hypervolume"] for row in log_rows if row["run"] == r + 1],
            }
        )
    obj = np.stack([-controllers.fitness, controllers.hidden.astype(float)], axis=-1)
    global_mask = np.asarray(pde.global_front_mask(jax.numpy.asarray(obj))) if len(obj) else np.zeros(0, bool)
    picked = np.nonzero(global_mask)[0]
    picked = picked[np.argsort(controllers.hidden[picked])]
    global_front = [
        {
            "fitness": controllers.fitness[i],
            "hidden": int(controllers.hidden[i]),
            "run": int(controllers.run[i]) + 1,
            "member": int(controllers.member[i]),
        }
        for i in picked
    ]
    return {"runs": runs, "global_front": global_front}
