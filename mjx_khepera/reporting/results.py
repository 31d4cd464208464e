"""The tests' results as the reports read them (`experiment.assess` makes them): summary.json's tables by name, and
the plotted paths with the worlds they ran in (Chin & Teo 2008, Tables 4-8, Figs 10-17)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from mjx_khepera.sim.arena import World


class Sections(NamedTuple):
    """summary.json's tables of the tests, by name: every `readings` (front, paper, population: Tables 4-8 each),
    the headline `tests` (Tables 4/5) and `robustness` (Tables 6-8), the `checks` the validity reads, and with a
    sweep the robustness of each variant."""

    readings: dict
    tests: dict
    robustness: dict
    checks: dict
    robustness_by_variant: list | None = None

    def to_json(self) -> dict:
        """The sections as summary.json (and replay.json) hold them, in this order."""
        return {name: value for name, value in self._asdict().items() if value is not None}


class PathPanel(NamedTuple):
    """Recorded paths in one world: (controllers, T, 3) poses, one every output.record_every control steps."""

    name: str  # the world's row: "evolution", a start ("TL"), an obstacle shift ("X+0.05"), "moving"
    world: World
    paths: np.ndarray


class PlottedPaths(NamedTuple):
    """The paths report.md draws, each with the world it ran in: the headline reading's fittest in the evolution
    environment (`tests`) and under the moving source, the robustness reading's fittest in every other start and
    obstacle shift; `labels`, each figure's legend (tests, robustness, moving_source)."""

    tests: PathPanel
    start_positions: tuple[PathPanel, ...]
    obstacles: tuple[PathPanel, ...]
    moving_source: PathPanel | None
    labels: dict[str, list[str]]

    def as_dict(self) -> dict:
        """Plain data: {"tests": paths, "start_positions": [(name, paths)], "obstacles": [...], "moving_source":
        paths, "labels": ...}, a family left out where it has no panel."""
        out = {"tests": self.tests.paths, "labels": self.labels}
        for family in ("start_positions", "obstacles"):
            if getattr(self, family):
                out[family] = [(panel.name, panel.paths) for panel in getattr(self, family)]
        if self.moving_source is not None:
            out["moving_source"] = self.moving_source.paths
        return out
