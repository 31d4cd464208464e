"""Does the evolved fitness rank controllers by test success? From finished runs' controllers.csv (every final
member: its last fitness, formula (1) or (2) over the evaluation's starts, and its successes in the start-pose and
obstacle worlds, 50 episodes each at the paper's settings); no simulation.

    python -m analysis.fitness_vs_success results/phototaxis results/heldout/phototaxis

Success is counted over the start-pose and obstacle episodes together, except where a member is chosen by its
success in one family of worlds: it is then judged in the other, so that the choice and the judgement never share
an episode.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from mjx_khepera._src.reporting.csv_files import read_controllers
from mjx_khepera._src.reporting.tables import bootstrap_interval, markdown_table


def spearman(x: np.ndarray, y: np.ndarray) -> float:
    """Rank correlation, ties at their mean rank."""

    def ranks(a: np.ndarray) -> np.ndarray:
        order = np.argsort(a, kind="stable")
        r = np.empty(a.size)
        r[order] = np.arange(a.size)
        for value in np.unique(a):  # ties: their mean rank
            r[a == value] = r[a == value].mean()
        return r

    return float(np.corrcoef(ranks(x), ranks(y))[0, 1])


def load_members(folders: list[Path]) -> dict[str, np.ndarray]:
    """Every final member of every run: run (unique across folders), fitness, start-pose and obstacle success."""
    rows = [(f"{i}:{r.run}", r) for i, f in enumerate(folders) for r in read_controllers(f / "controllers.csv")]
    episodes = lambda family: np.array([float(r.episodes[family]) for _, r in rows])  # noqa: E731
    successes = lambda family: np.array([float(r.successes[family]) for _, r in rows])  # noqa: E731
    rate = lambda family: successes(family) / np.maximum(episodes(family), 1)  # noqa: E731
    both = successes("start_positions") + successes("obstacles")
    return {
        "run": np.array([run for run, _ in rows]),
        "fitness": np.array([np.nan if r.fitness is None else r.fitness for _, r in rows]),
        "start": rate("start_positions"),
        "obstacles": rate("obstacles"),
        "both": both / np.maximum(episodes("start_positions") + episodes("obstacles"), 1),
    }


JUDGES = ("start", "obstacles")  # the two families of worlds a chosen member is judged in
OTHER = {"start": "obstacles", "obstacles": "start"}


def by_fitness_quintile(m: dict[str, np.ndarray]) -> str:
    edges = np.quantile(m["fitness"], np.linspace(0, 1, 6))
    rows = []
    for q, (lo, hi) in enumerate(zip(edges[:-1], edges[1:])):
        inside = (m["fitness"] >= lo) & ((m["fitness"] < hi) if q < 4 else (m["fitness"] <= hi))
        rate = m["both"][inside]
        rows.append([q + 1, f"{lo:.3f}-{hi:.3f}", inside.sum(), f"{100 * rate.mean():.1f}",
                     f"{100 * (rate >= 0.95).mean():.0f} %"])  # fmt: skip
    header = ["fitness quintile", "fitness", "members", "success %", "members >= 95 % success"]
    return markdown_table(header, rows)


def chosen_members(m: dict[str, np.ndarray]) -> str:
    """Per run: the fittest member and the member best in one family of worlds, both judged in the other."""
    runs = [np.flatnonzero(m["run"] == run) for run in np.unique(m["run"])]
    fittest = np.array([idx[np.argmax(m["fitness"][idx])] for idx in runs])
    best_in = {f: np.array([idx[np.argmax(m[f][idx])] for idx in runs]) for f in JUDGES}
    per_run = {  # name -> judging family -> each run's success %
        "the fittest": {j: 100 * m[j][fittest] for j in JUDGES},
        "the best in the other family": {j: 100 * m[j][best_in[OTHER[j]]] for j in JUDGES},
        "every member (mean)": {j: 100 * np.array([m[j][idx].mean() for idx in runs]) for j in JUDGES},
    }
    per_run["difference: the best in the other family - the fittest"] = {
        j: per_run["the best in the other family"][j] - per_run["the fittest"][j] for j in JUDGES
    }
    header = ["member of each run", "judged on start poses %", "judged in the obstacle worlds %"]
    rows = [[name, *(_with_interval(by_judge[j]) for j in JUDGES)] for name, by_judge in per_run.items()]
    correlation = spearman(m["fitness"][fittest], m["both"][fittest])
    return markdown_table(header, rows) + (
        "\n\nMean over runs [95 % bootstrap interval over runs]. Across runs, the fittest member's fitness against "
        f"its success: rank correlation {correlation:.2f} ({len(runs)} runs)."
    )


def _with_interval(values: np.ndarray) -> str:
    low, high = bootstrap_interval(list(values))
    return f"{values.mean():.1f} [{low:.1f}, {high:.1f}]"


def report(m: dict[str, np.ndarray]) -> str:
    top = m["fitness"] >= np.quantile(m["fitness"], 0.75)
    lines = [
        f"{m['fitness'].size} final members of {np.unique(m['run']).size} runs. Rank correlation of fitness with "
        f"success: {spearman(m['fitness'], m['both']):.2f} over every member, "
        f"{spearman(m['fitness'][top], m['both'][top]):.2f} within the fittest quarter.",
        "",
        by_fitness_quintile(m),
        "",
        chosen_members(m),
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("runs", nargs="+", type=Path, help="finished runs' folders (controllers.csv)")
    args = p.parse_args(argv)
    missing = [str(r) for r in args.runs if not (r / "controllers.csv").is_file()]
    if missing:
        print(f"error: no controllers.csv in {missing}", file=sys.stderr)
        return 2
    print(report(load_members(args.runs)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
