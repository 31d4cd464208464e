"""Small building blocks of the reports: Markdown tables, the spread of a figure over repeats, global fronts."""

from __future__ import annotations

import numpy as np

from mjx_khepera._src.reporting.results import FrontMember, Spread
from pde import nondominated_mask

BOOTSTRAP_DRAWS = 10_000


def markdown_table(header: list[str], rows: list[list]) -> str:
    """A GitHub Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return "\n".join(lines + ["| " + " | ".join(str(c) for c in row) + " |" for row in rows])


def spread(values: list[float | None]) -> Spread:
    """The values' spread (None ones left out)."""
    a = np.array([v for v in values if v is not None], dtype=float)
    if not a.size:
        return Spread(None, None, None, None, 0)
    return Spread(float(a.mean()), float(a.std(ddof=1)) if a.size > 1 else 0.0, float(a.min()), float(a.max()), a.size)


def front_hidden_units(fronts: list[tuple[FrontMember, ...]]) -> list[int]:
    """The hidden-unit counts on the global front of several runs' fronts."""
    pool = np.array([[-p.fitness, p.hidden] for f in fronts for p in f], float).reshape(-1, 2)
    return sorted({int(h) for h in pool[np.asarray(nondominated_mask(pool)), 1]}) if len(pool) else []


def bootstrap_interval(values: list[float], seed: int = 0) -> tuple[float, float] | None:
    """95 % percentile bootstrap interval of the mean of `values` (resampled with replacement; over repeats, whole
    runs are resampled, since a run's episodes are not independent)."""
    a = np.asarray([v for v in values if v is not None], float)
    if a.size == 0:
        return None
    draws = np.random.default_rng(seed).choice(a, (BOOTSTRAP_DRAWS, a.size)).mean(-1)
    return float(np.percentile(draws, 2.5)), float(np.percentile(draws, 97.5))


def left_out_note(left_out: dict[str, str] | None) -> str:
    """The runs a table leaves out for failing their validity checks, one Markdown paragraph ("" for none)."""
    if not left_out:
        return ""
    runs = "; ".join(f"`{folder}` ({why})" for folder, why in left_out.items())
    return f"Left out, having failed their validity checks: {runs}.\n"
