"""The landscape check's results, typed (`experiment.landscape` makes them, `landscape_table` shows them): each
setting's panel of controllers, scored on the same episodes, and the objective's verdict. `as_json` is the one
place they become the landscape page's JSON and the hand-wired ceiling's entry in the held-out tables."""

from __future__ import annotations

import dataclasses
from typing import Any

from mjx_khepera._src.reporting.results import frozen


@frozen
class PanelRow:
    """One controller of the panel under one setting: its mean fitness, success % at the success radius and at the
    lamp's saturation radius (None without a lamp), and its mean time taken, s (None if it never got there)."""

    controller: str
    kind: str  # "hand-wired", "exploiter" or "evolved"
    fitness: float
    success_rate: float
    success_rate_saturation: float | None
    time_s: float | None


@frozen
class LandscapeSetting:
    """One setting of the check: whether its objective ranks the panel by success (`points_at_source`)."""

    overrides: dict[str, Any]
    success_radius_m: float
    saturation_radius_m: float | None
    spearman_rho: float
    spearman_rho_evolved: float | None
    fittest: PanelRow
    fittest_quarter_success_rate: float
    best_quarter_success_rate: float
    hand_wired_fitness: float
    points_at_source: bool
    rows: tuple[PanelRow, ...]


@frozen
class HandWiredCeiling(PanelRow):
    """The most successful hand-wired vehicle of a task, on `episodes` episodes of the evolution world (key
    `seed`): what a controller that homes in achieves in this model."""

    episodes: int = 0
    seed: int = 0


@frozen
class LandscapeContext:
    """How a landscape page was made: its command, the episodes each controller ran, their key's seed, and what
    the panel's evolved members are (empty without any)."""

    command: str
    episodes: int
    seed: int
    panel: str


def as_json(result: LandscapeSetting | PanelRow | LandscapeContext) -> dict:
    """Plain data for a JSON file, fields in their order."""
    return dataclasses.asdict(result)
