"""Figures in the style of Chin & Teo (2008): the arena's top view, robots and their IR rays, trajectories
(Figs 10, 11, 13, 15, 17), Pareto fronts of fitness against hidden units (Figs 8, 9), hypervolume per generation
and sensor readings against time.

Matplotlib without pyplot: each function draws on the `ax` it is given or on a new `Figure` (Agg canvas, nothing
registered globally, so nothing leaks in loops or needs closing) and returns the axes it drew on; `ax.figure`
is the figure, which Jupyter displays and `save` writes. Lengths are metres, top view: x right, y up.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Rectangle
from matplotlib.ticker import MaxNLocator
from matplotlib.transforms import ScaledTranslation
from numpy.typing import ArrayLike

from mjx_khepera._src.config import EnvConfig
from mjx_khepera._src.files import write_png
from mjx_khepera._src.sim.arena import World, obstacle_half_sizes, wall_boxes
from mjx_khepera._src.sim.sensors import sensor_rays
from mjx_khepera._src.tasks import source_area, success_radius, task_of

WALL_COLOR, OBSTACLE_COLOR, SOURCE_COLOR, ROBOT_COLOR = "#8c7356", "#3359cc", "#2ca02c", "#1a9933"
# The Khepera's eight sensors by where they face (Khepera1.proto): left 85 and 45 degrees, two ahead, right 45
# and 85, two behind.
SENSOR_NAMES = ("0 left", "1 left 45", "2 front", "3 front", "4 right 45", "5 right", "6 rear", "7 rear")


def new_axes(ax: Axes | None = None, figsize: tuple[float, float] = (5.0, 5.0)) -> Axes:
    """`ax`, or the axes of a new figure of `figsize` inches."""
    return ax if ax is not None else Figure(figsize=figsize, layout="constrained").add_subplot()


def _box(ax: Axes, x: float, y: float, hx: float, hy: float, color: str) -> None:
    ax.add_patch(Rectangle((x - hx, y - hy), 2 * hx, 2 * hy, facecolor=color, edgecolor="none"))


def draw_arena(ax: Axes | None, cfg: EnvConfig, world: World | None = None, labels: bool = True) -> Axes:
    """Top view of the walls, the obstacles (at `world`'s positions, else the config's; parked ones are left out),
    the source of each period of the schedule with its circle (rf_localization: the emitter's range, the paper's
    signal source area; phototaxis: the lamp and the success radius) and, lightly, the named start poses."""
    ax, arena = new_axes(ax), cfg.arena
    for x, y, hx, hy in wall_boxes(arena).tolist():
        _box(ax, x, y, hx, hy, WALL_COLOR)
    centres = np.array([o.center for o in arena.obstacles]) if world is None else np.asarray(world.obstacle_xy)
    for (x, y), (hx, hy) in zip(centres.reshape(-1, 2).tolist(), obstacle_half_sizes(arena).tolist()):
        if max(abs(x), abs(y)) < arena.half:
            _box(ax, x, y, hx, hy, OBSTACLE_COLOR)
    sources = [arena.source_spots[n] for n in arena.source] if world is None else np.asarray(world.source_xy)
    _draw_sources(ax, cfg, np.asarray(sources, np.float64).reshape(-1, 2))
    if labels:
        for name, (x, y, _) in arena.start_poses.items():
            ax.text(x, y - 0.045, name, color="0.5", fontsize=8, ha="center", va="top", alpha=0.8)
    margin = arena.wall_thickness + 0.02
    ax.set(xlim=(-arena.half - margin, arena.half + margin), ylim=(-arena.half - margin, arena.half + margin))
    ax.set(aspect="equal", xlabel="x (m)", ylabel="y (m)")
    return ax


def _draw_sources(ax: Axes, cfg: EnvConfig, sources: np.ndarray) -> None:
    """The source(s) with their circles; a schedule of several periods is numbered in order (the paper's Fig. 7).
    The first source's marker and circles carry legend labels (the success zone, with its radius)."""
    task = task_of(cfg)
    radius, success = source_area(cfg), success_radius(cfg)
    marker, name = task.source_marker, task.source_label
    shaded = f"success zone (r = {success:g} m)" if success == radius else f"{name}'s area (r = {radius:g} m)"
    for k, (x, y) in enumerate(sources.tolist()):
        first = k == 0
        ax.add_patch(
            Circle((x, y), radius, facecolor=SOURCE_COLOR, alpha=0.12, edgecolor=SOURCE_COLOR,
                   label=shaded if first else None)
        )  # fmt: skip
        if success != radius:
            label = f"success zone (r = {success:g} m)" if first else None
            ax.add_patch(Circle((x, y), success, fill=False, edgecolor=SOURCE_COLOR, linestyle="--", label=label))
        label = (name if len(sources) == 1 else f"{name}, periods in order") if first else None
        ax.plot(x, y, marker, color=SOURCE_COLOR, markersize=10, label=label)
        if len(sources) > 1:
            ax.annotate(str(k + 1), (x, y), xytext=(5, 5), textcoords="offset points", color=SOURCE_COLOR)


def draw_robot(
    ax: Axes | None, pose: ArrayLike, cfg: EnvConfig, rays: bool = True, readings: ArrayLike | None = None
) -> Axes:
    """The Khepera at `pose` (x, y in m, heading in rad): body, heading and its 8 IR rays (cfg.sensors.ir_range
    long), shaded by `readings` (8,) from pale (0, nothing seen) to red (ir_max_value, touching) when given."""
    ax, pose = new_axes(ax), np.asarray(pose, np.float64)
    x, y, heading = pose.tolist()
    radius = cfg.robot.body_radius
    ax.add_patch(Circle((x, y), radius, facecolor=ROBOT_COLOR, edgecolor="black", linewidth=0.8, zorder=3))
    ax.plot([x, x + radius * np.cos(heading)], [y, y + radius * np.sin(heading)], color="white", zorder=4)
    if rays:
        origins, directions = sensor_rays(np, pose, cfg.robot)
        ends = origins + cfg.sensors.ir_range * directions
        level = np.zeros(8) if readings is None else np.clip(np.asarray(readings) / cfg.sensors.ir_max_value, 0, 1)
        for o, e, v in zip(origins, ends, level):
            color = (1.0, 0.8 * (1 - v), 0.8 * (1 - v)) if readings is not None else (0.9, 0.5, 0.1)
            ax.plot([o[0], e[0]], [o[1], e[1]], color=color, linewidth=1.0 + 2 * v, zorder=2)
    return ax


STILL_M = 0.01  # a path that never leaves a circle this wide round its start is named as such in the legend


def draw_trajectories(
    ax: Axes | None,
    trajectories: ArrayLike,
    labels: Sequence[str] | None = None,
    colors: Sequence[str] | None = None,
    legend: bool = True,
) -> Axes:
    """Paths (N, T, 3) or (T, 3) of poses (a rollout's recorded trajectory: start pose first), each with a round
    marker at its start and a small dark square at its end (the paper's Figs 10-17: "Round object = starting
    position, small dark rectangle = ending location"). NaN poses leave gaps. With labels (and `legend`), a legend
    beside the arena names each path (those that stay within STILL_M of their start say so: their line hides
    under the start marker), the start and end markers and the source's circles."""
    ax, paths = new_axes(ax), np.asarray(trajectories, np.float64)
    paths = paths[None] if paths.ndim == 2 else paths
    for n, path in enumerate(paths):
        color = colors[n] if colors is not None else f"C{n % 10}"
        label = labels[n] if labels else None
        if label is not None and np.nanmax(np.linalg.norm(path[:, :2] - path[0, :2], axis=-1), initial=0) < STILL_M:
            label += " (stays at its start)"
        ax.plot(path[:, 0], path[:, 1], color=color, linewidth=1.2, label=label)
        ax.plot(*path[0, :2], "o", color=color, markeredgecolor="black", markersize=8, zorder=5)
        ax.plot(*path[-1, :2], "s", color="0.15", markeredgecolor=color, markersize=5, zorder=5)
    if labels and legend:
        handles, names = ax.get_legend_handles_labels()
        handles += list(path_markers().values())
        names += list(path_markers())
        ax.legend(handles, names, fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return ax


def path_markers() -> dict[str, Line2D]:
    """Legend entries for draw_trajectories' start and end markers."""
    start = Line2D([], [], marker="o", linestyle="none", color="0.7", markeredgecolor="black", markersize=8)
    end = Line2D([], [], marker="s", linestyle="none", color="0.15", markersize=5)
    return {"start (colour of its path)": start, "end": end}


def paths_figure(
    panels: Sequence[tuple[str, World, ArrayLike]],
    cfg: EnvConfig,
    labels: Sequence[str] | None = None,
    title: str = "",
    columns: int = 3,
) -> Figure:
    """One arena panel per (title, world, paths (N, T, 3)), in a grid of at most `columns`, and one legend (the
    paths of the first panel, by `labels`; the markers; the source's circles) in a spare cell of the grid, or in a
    column of its own beside it."""
    columns = max(1, min(columns, len(panels)))
    rows = -(-len(panels) // columns)
    own_column = bool(labels) and rows * columns == len(panels)
    ratios = [1.0] * columns + ([0.95] if own_column else [])
    width = 3.7 * sum(ratios)
    fig = Figure(figsize=(width, 3.9 * rows + 0.35 * (title.count("\n") + 1) + 0.15), layout="constrained")
    grid = fig.subplots(rows, len(ratios), squeeze=False, gridspec_kw={"width_ratios": ratios})
    axes = list(grid[:, :columns].ravel())
    for ax, (name, world, paths) in zip(axes, panels):
        draw_arena(ax, cfg, world)
        paths = np.asarray(paths)
        draw_trajectories(ax, paths, labels=list(labels)[: len(paths)] if labels else None, legend=False)
        ax.set_title(name, fontsize=11)
        ax.tick_params(labelsize=9)
    unused = axes[len(panels) :] + (list(grid[:, -1]) if own_column else [])
    for ax in unused:
        ax.axis("off")
    if labels:
        handles, names = axes[0].get_legend_handles_labels()
        handles += list(path_markers().values())
        names += list(path_markers())
        cell = grid[0, -1] if own_column else axes[-1]
        cell.legend(handles, names, fontsize=9 if own_column else 10, loc="upper left" if own_column else "center",
                    frameon=False, borderaxespad=0.0)  # fmt: skip
    if title:
        fig.suptitle(title, fontsize=12)
    return fig


RUN_MARKERS = ("o", "s", "^", "v", "D", "P", "X", "<", ">", "h")
NUDGE_PT = 3.0  # points: each run's front is drawn this far sideways from the last, so coinciding points show


def plot_fronts(
    fronts_per_run: Sequence[Sequence[tuple[float, float]]],
    global_front: Sequence[tuple[float, float]],
    ax: Axes | None = None,
    ylabel: str = "fitness",
    title: str | None = "Pareto fronts: each run's and the global front",
) -> Axes:
    """Each run's Pareto front and the global front (dotted) as fitness (y) against hidden units (x), Figs 8-9.
    Fronts are lists of (hidden units, fitness) pairs; each is drawn in order of hidden units. Runs differ in
    marker and are drawn NUDGE_PT points sideways of each other (the data stay exact; only the drawing shifts),
    with hollow markers, so a run whose points lie under another's or under the global front stays visible."""
    ax = new_axes(ax, (6.4, 4.4))
    count = len(fronts_per_run)
    for n, front in enumerate(fronts_per_run):
        h, f = _sorted_front(front)
        shift = ScaledTranslation((n - (count - 1) / 2) * NUDGE_PT / 72, 0, ax.figure.dpi_scale_trans)
        ax.plot(
            h, f, RUN_MARKERS[n % len(RUN_MARKERS)] + "-", color=f"C{n % 10}", markersize=6, linewidth=1,
            markerfacecolor="none", markeredgewidth=1.4, alpha=0.9, label=f"run {n + 1}",
            transform=ax.transData + shift,
        )  # fmt: skip
        ax.update_datalim(np.column_stack([h, f]))  # a shifted line does not widen the axes' limits by itself
    h, f = _sorted_front(global_front)
    ax.plot(h, f, "D:", color="black", markersize=11, linewidth=2, markerfacecolor="none", label="global", zorder=1)
    ax.autoscale_view()
    ax.set(xlabel="hidden units", ylabel=ylabel)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.legend(fontsize=8, ncols=2 if count > 5 else 1, loc="best")
    if title:
        note = "\n(runs nudged sideways so that coinciding points stay visible)" if count > 1 else ""
        ax.set_title(title + note, fontsize=10)
    return ax


def _sorted_front(front: Sequence[tuple[float, float]]) -> tuple[np.ndarray, np.ndarray]:
    points = np.asarray(front, np.float64).reshape(-1, 2)
    points = points[np.argsort(points[:, 0], kind="stable")]
    return points[:, 0], points[:, 1]


def plot_hypervolume(
    hv_per_run_per_generation: Sequence[Sequence[float]],
    ax: Axes | None = None,
    reference: tuple[float, float] | None = None,
    title: str | None = "Hypervolume of each run's front by generation",
) -> Axes:
    """Hypervolume against generation: a thin line per run (in the legend) and their mean (runs may differ in
    length: the mean at a generation is over the runs that reached it); whole-number generation ticks. reference:
    the (fitness, hidden units) point the hypervolume is measured from, stated under the title."""
    ax = new_axes(ax, (6.4, 4.4))
    runs = [np.asarray(run, np.float64) for run in hv_per_run_per_generation]
    padded = np.full((len(runs), max(len(r) for r in runs)), np.nan)
    generations = np.arange(1, padded.shape[1] + 1)  # as generations.csv counts them: 1 after the first
    for n, run in enumerate(runs):
        padded[n, : len(run)] = run
        ax.plot(generations[: len(run)], run, color=f"C{n % 10}", linewidth=0.9, alpha=0.7, label=f"run {n + 1}")
    ax.plot(generations, np.nanmean(padded, axis=0), color="black", linewidth=2, label="mean")
    ax.set(xlabel="generation", ylabel="hypervolume (fitness x hidden units)")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.legend(fontsize=8, ncols=2 if len(runs) > 6 else 1, loc="lower right")
    if title or reference is not None:
        fitness, hidden = reference if reference is not None else (None, None)
        note = f"reference point: fitness {fitness:g}, {hidden:g} hidden units" if reference is not None else ""
        ax.set_title("\n".join(filter(None, (title, note))), fontsize=10)
    return ax


def plot_sensor_traces(
    time_s: ArrayLike,
    traces: Mapping[str, ArrayLike],
    axes: Sequence[Axes] | None = None,
    channels: Mapping[str, Sequence[str]] | None = None,
) -> list[Axes]:
    """One panel per named trace, (T,) or (T, channels), against time (s) on a shared x axis. `channels` names a
    trace's channels (e.g. {"wheel command": ("left", "right")}); else eight are labelled by sensor (SENSOR_NAMES:
    the Khepera's 0-7, left to right, then the rear) and any other count by number."""
    if axes is None:
        fig = Figure(figsize=(7.0, 1.8 * len(traces) + 0.4), layout="constrained")
        axes = list(fig.subplots(len(traces), 1, sharex=True, squeeze=False)[:, 0])
    time_s = np.asarray(time_s)
    for ax, (name, values) in zip(axes, traces.items()):
        values = np.asarray(values).reshape(len(time_s), -1)
        names, title = _channel_names(values.shape[1], (channels or {}).get(name))
        for c in range(values.shape[1]):
            ax.plot(time_s, values[:, c], linewidth=0.9, label=names[c] if values.shape[1] > 1 else None)
        ax.set_ylabel(name)
        if values.shape[1] > 1:
            ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), title=title, title_fontsize=7)
    axes[-1].set_xlabel("time (s)")
    return list(axes)


def _channel_names(count: int, given: Sequence[str] | None) -> tuple[list[str], str | None]:
    """A trace's channel labels and its legend's title."""
    if given is not None:
        return list(given), None
    if count == len(SENSOR_NAMES):
        return list(SENSOR_NAMES), "sensor"
    return [str(c) for c in range(count)], "channel"


def save(fig: Figure, path: str | os.PathLike, dpi: int = 120) -> Path:
    """Write `fig` as a PNG at `path` (atomically, ordinary permissions: mjx_khepera._src.files)."""
    return write_png(path, fig, dpi)
