"""The paths a run's report plots (`reporting.results.PlottedPaths`), picked from the tests' episodes
(`experiment.assess`): the fittest controllers' in the evolution environment and under the moving source, the
fittest one's in each other robustness environment."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from mjx_khepera._src.reporting.results import PathLabels, PathPanel, PlottedPaths

if TYPE_CHECKING:
    from mjx_khepera._src.experiment.assess import Controllers, Trials


def plotted_paths(
    static: Trials, moving: Trials | None, everyone: Controllers, shown, robust_shown, count: int
) -> PlottedPaths:
    """The plotted paths: the `count` (evaluation.num_trajectories) fittest controllers of the headline reading in
    the evolution environment and the moving source; its fittest in each other robustness environment."""
    worlds, world_index = static.worlds, static.world_index
    first = lambda i: int(np.argmax(world_index == i))  # noqa: E731  (an environment's first episode column)
    panel = lambda i, which: PathPanel(worlds[i].name, worlds[i].world, static.paths[which, first(i)])  # noqa: E731
    labels = PathLabels(
        tests=_labels(everyone, shown[:count]),
        robustness=_labels(everyone, robust_shown[:1]),
        moving_source=_labels(everyone, robust_shown[:count]),
    )
    of_family = lambda family: [i for i, e in enumerate(worlds) if e.family == family]  # noqa: E731
    robust = {family: () for family in ("start_positions", "obstacles")}
    moving_panel = None
    if robust_shown.size:
        robust = {family: tuple(panel(i, robust_shown[:1]) for i in of_family(family)) for family in robust}
        if moving is not None:
            world = moving.worlds[0]
            moving_panel = PathPanel(world.name, world.world, moving.paths[robust_shown[:count], 0])
    tests = panel(of_family("tests")[0], shown[:count])
    return PlottedPaths(tests, robust["start_positions"], robust["obstacles"], moving_panel, labels)


def _labels(controllers: Controllers, which: np.ndarray) -> list[str]:
    """Each controller as a legend names it: its run (from 1) and its hidden units."""
    return [f"run {controllers.run[i] + 1}, {controllers.hidden[i]} hidden" for i in which]
