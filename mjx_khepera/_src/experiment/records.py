"""Records of a run: the per-generation log's rows (generations.csv), the evolved genomes (npz), the evolution's
fronts (summary.json's `evolution`, a typed `results.EvolutionSummary`).
"""

from __future__ import annotations

from pathlib import Path

import jax
import numpy as np

import pde
from mjx_khepera._src.experiment.assess import Controllers
from mjx_khepera._src.files import open_npz, write_npz
from mjx_khepera._src.reporting.results import EvolutionSummary, FrontMember, GenerationRow, RunEvolution


def generation_rows(generation: int, objectives: np.ndarray, history, num_hidden: int) -> list[GenerationRow]:
    """One log row per repeat (history: `evolution.generation.GenerationLog`): best fitness per hidden-unit count
    over the members, front size, hypervolume, diverged episodes' members, evaluations, vacant slots."""
    rows = []
    for run, obj in enumerate(np.asarray(objectives)):
        fitness, hidden = -obj[:, 0], obj[:, 1].astype(int)
        members = np.asarray(history.members)[run]
        finite = np.isfinite(fitness) & members
        best = [fitness[(hidden == h) & finite] for h in range(num_hidden + 1)]
        rows.append(
            GenerationRow(
                generation=generation,
                run=run + 1,  # runs count from 1 in every file and report
                best_fitness=float(np.max(fitness[finite])) if finite.any() else None,
                front_size=int(np.asarray(history.front_size)[run]),
                hypervolume=float(np.asarray(history.hypervolume)[run]),
                diverged=int(np.isnan(fitness).sum()),
                best_by_hidden=tuple(float(b.max()) if b.size else None for b in best),
                evaluations=int(np.asarray(history.evaluations)[run]),
                vacant=int((~members).sum()),
            )
        )
    return rows


def save_genomes(path: Path, population: pde.MaskedNetwork, objectives, controllers: Controllers) -> None:
    """Every repeat's final population and objectives, and which members are its Pareto controllers, so any
    controller can be reloaded (`load_genome`) and replayed."""
    arrays = {f"population_{k}": np.asarray(v) for k, v in population._asdict().items()}
    arrays |= {"objectives": np.asarray(objectives), "pareto_run": controllers.run, "pareto_member": controllers.member}
    write_npz(path, arrays, compressed=True)


def read_genomes(path: str | Path) -> tuple[pde.MaskedNetwork, np.ndarray]:
    """Every run's final evaluated population (numpy leaves (runs, pop, ...)) and its (runs, pop, 2) objectives,
    from genomes.npz (`save_genomes`): the one place that file is read."""
    with open_npz(path) as f:
        return pde.MaskedNetwork(*(f[f"population_{k}"] for k in pde.MaskedNetwork._fields)), f["objectives"]


def load_genome(path: str | Path, run: int, member: int) -> pde.MaskedNetwork:
    """One evolved controller from genomes.npz: run counted from 1 (as in summary.json), member from 0."""
    population, _ = read_genomes(path)
    return jax.tree.map(lambda x: jax.numpy.asarray(x[run - 1, member]), population)


def evolution_section(
    seeds: tuple[int, ...], controllers: Controllers, log_rows: list[GenerationRow]
) -> EvolutionSummary:
    """Each run's final front and hypervolume by generation, and the global front over all runs."""
    member = lambda i, run=None: FrontMember(  # noqa: E731
        _fitness(controllers.fitness[i]), int(controllers.hidden[i]), int(controllers.member[i]), run
    )
    runs = []
    for r, seed in enumerate(seeds):
        mine = np.nonzero(controllers.run == r)[0]
        order = mine[np.argsort(controllers.hidden[mine])]
        volume = tuple(row.hypervolume for row in log_rows if row.run == r + 1)
        runs.append(RunEvolution(seed, tuple(member(i) for i in order), volume))
    obj = np.stack([-controllers.fitness, controllers.hidden.astype(float)], axis=-1)
    global_mask = np.asarray(jax.jit(pde.global_front_mask)(obj.astype(np.float32))) if len(obj) else np.zeros(0, bool)
    picked = np.nonzero(global_mask)[0]
    picked = picked[np.argsort(controllers.hidden[picked])]
    return EvolutionSummary(tuple(runs), tuple(member(i, int(controllers.run[i]) + 1) for i in picked))


def _fitness(value) -> float | None:
    """A member's fitness as summary.json holds it: None where it diverged."""
    return float(value) if np.isfinite(value) else None
