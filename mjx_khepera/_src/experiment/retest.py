"""Replaying an experiment from its files: the controllers reloaded from genomes.npz, the paper's tests run
again keeping every controller's test path (Chin & Teo 2008, Sections VII-VIII, Figs 10-17), and one recorded path
animated as a GIF.

`replay` calls `assess.assess` with the run's own config, so in the process that ran the experiment it reuses the
compiled test programs (same config, same shapes) and costs only the episodes. Record paths densely with
`output.record_every` (1: every control step, 32 ms) before the run if they are to be animated.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from matplotlib.animation import PillowWriter
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

import pde
from mjx_khepera._src.config import EnvConfig, ExperimentConfig
from mjx_khepera._src.evolution.settings import run_plan, run_settings
from mjx_khepera._src.experiment import assess
from mjx_khepera._src.experiment.records import read_genomes
from mjx_khepera._src.files import atomic
from mjx_khepera._src.reporting import plots
from mjx_khepera._src.sim.arena import World, mjx_model, source_at


def load_final(path: str | Path) -> tuple[pde.MaskedNetwork, np.ndarray]:
    """Every run's final evaluated population (leaves (runs, pop, ...)) and its (runs, pop, 2) objectives, from
    genomes.npz."""
    population, objectives = read_genomes(path)
    return jax.tree.map(jnp.asarray, population), objectives


def load_controllers(path: str | Path, which: str = "front") -> assess.Controllers:
    """The controllers the pipeline tested, in its order: every run's Pareto "front" or whole "population"
    (`evaluation.test_controllers` / `robustness_controllers`); fitness and hidden units are the last
    generation's."""
    return assess.select_controllers(which, *load_final(path))


def fittest_first(controllers: assess.Controllers) -> assess.Controllers:
    """The same controllers, highest evolution fitness first (ties: fewer hidden units first): the order of
    `replay`'s (and the report's) paths."""
    order = assess.fittest_first(controllers, np.arange(controllers.run.size))
    return jax.tree.map(lambda x: x[order], controllers)


def replay(
    cfg: ExperimentConfig,
    population: pde.MaskedNetwork,
    objectives: np.ndarray,
    key: jax.Array | None = None,
) -> assess.Assessment:
    """The paper's tests again over every final member (`load_final`), under every reading; `assess.assess`'s
    results and controller rows, with the first test episode of every controller of the headline reading kept
    ("tests": (K, T, 3), fittest first: `fittest_first(load_controllers(path, reading))`'s order) and the
    fittest's path in each robustness environment. key: default the pipeline's, so the episodes are those of
    summary.json."""
    every = dataclasses.replace(
        cfg.evaluation, num_trajectories=population.hidden_mask.shape[0] * population.hidden_mask.shape[1]
    )
    plan = run_plan(dataclasses.replace(cfg, evaluation=every))
    key = assess.tests_key(plan) if key is None else key
    return assess.assess(key, mjx_model(cfg.env), population, objectives, run_settings(plan), plan)


def animate(
    cfg: EnvConfig,
    world: World,
    path: ArrayLike,
    out: str | Path,
    record_period_s: float,
    frames: int = 40,
    fps: int = 10,
    title: str = "",
    size_in: float = 3.2,
    dpi: int = 80,
) -> Path:
    """A GIF of one recorded path (T, 3) of poses (start pose first, then one every `record_period_s` s,
    i.e. output.record_every x sim.control_period): the arena of `world`, the robot with its IR rays and its
    trail, `frames` frames evenly spaced over the path. Where the source moves (several periods), the one
    active at each frame is ringed. Returns the GIF's path."""
    path, out = np.asarray(path, np.float64), Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    picks = np.unique(np.linspace(0, len(path) - 1, frames).round().astype(int))
    fig = Figure(figsize=(size_in, size_in), layout="constrained")
    FigureCanvasAgg(fig)  # PillowWriter reads the frames from an Agg canvas
    ax = plots.draw_arena(fig.add_subplot(), cfg, world, labels=False)
    ax.set(xticks=[], yticks=[], xlabel="", ylabel="")  # tick labels would dominate the drawing time
    ax.set_title(f"{title}  t = 0.0 s".strip(), fontsize=9)  # laid out with the title's room
    fig.get_layout_engine().execute(fig)  # lay out once: the frames only move the robot
    fig.set_layout_engine("none")
    sources = np.asarray(world.source_xy, np.float64).reshape(-1, 2)
    static = (len(ax.lines), len(ax.patches))

    def draw(i: int) -> None:
        for artist in ax.lines[static[0] :] + ax.patches[static[1] :]:
            artist.remove()
        t = i * record_period_s
        if len(sources) > 1:
            x, y = source_at(sources, np.float64(t), cfg.arena.source_period_s)
            ax.plot(x, y, "o", markersize=18, markerfacecolor="none", markeredgecolor="red", markeredgewidth=2)
        ax.plot(path[: i + 1, 0], path[: i + 1, 1], color="C0", linewidth=1.2)
        plots.draw_robot(ax, path[i], cfg)
        ax.set_title(f"{title}  t = {t:4.1f} s".strip(), fontsize=9)

    def save(tmp: Path) -> None:  # atomically, like every other file (the temporary name ends in .gif)
        writer = PillowWriter(fps=fps)
        with writer.saving(fig, tmp, dpi):
            for i in picks.tolist():
                draw(i)
                writer.grab_frame()

    return atomic(out, save)
