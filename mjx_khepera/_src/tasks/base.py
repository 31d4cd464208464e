"""What a behaviour is (`Task`), the registry of them, and the task's traced settings (`TaskParams`).

A task says what the network sees (`observe`), what a control step scores (`score`, formula (1) or (2) for the
paper's two), what counts as reaching the source (`default_success_radius`), its world (`default_env`) and how to
draw its source. Adding one is one file and one `register(Task(...))`; every layer above (rollout, evolution,
tests, reports, commands) looks tasks up by `env.task.behaviour`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from mjx_khepera._src.config import EnvConfig, SensorConfig, TaskConfig
from mjx_khepera._src.config.traced import traced_params
from mjx_khepera._src.registry import Registry
from mjx_khepera._src.sim.env import Readings
from mjx_khepera._src.sim.world_params import WorldParams
from mjx_khepera._src.tasks.terms import StepTerms


@dataclasses.dataclass(frozen=True)
class Task:
    """A behaviour. Functions take an array namespace `xp` (numpy or jax.numpy) and any leading batch axes.

    observe(xp, readings, params) -> (..., num_inputs) the network's inputs (params: the `WorldParams`);
    score(xp, terms) -> (...) a control step's score (to maximise; an episode's fitness is its mean);
    default_success_radius(sensors) -> m, where env.task.success_radius is None;
    default_env() -> the task's world (EnvConfig) for `mjx_khepera.make`;
    source_label, source_marker: how plots draw the source; source_area(cfg) -> m, the radius shaded around it.
    """

    name: str
    num_inputs: int
    observe: Callable[[Any, Readings, WorldParams], Any]
    score: Callable[[Any, StepTerms], Any]
    default_success_radius: Callable[[SensorConfig], float]
    default_env: Callable[[], EnvConfig]
    source_label: str = "source"
    source_marker: str = "o"
    source_area: Callable[[EnvConfig], float] | None = None


def check_task(task: Task) -> None:
    """A TypeError naming what a malformed task gets wrong (before it is ever run)."""
    if isinstance(task.num_inputs, bool) or not isinstance(task.num_inputs, int) or task.num_inputs < 1:
        raise TypeError(f"register: task {task.name!r}: num_inputs must be an integer >= 1, got {task.num_inputs!r}")
    for name in ("observe", "score", "default_success_radius", "default_env"):
        if not callable(getattr(task, name)):
            raise TypeError(f"register: task {task.name!r}: {name} must be callable, got {getattr(task, name)!r}")
    if task.source_area is not None and not callable(task.source_area):
        raise TypeError(f"register: task {task.name!r}: source_area must be callable or None")


TASKS = Registry("task", "env.task.behaviour", Task, check_task)
register = TASKS.register  # register(Task(...)): add a task under its name (replace=True to replace one)
get = TASKS.lookup  # get(name): the registered task, or a ConfigError naming the key and the known tasks


def task_of(cfg: EnvConfig) -> Task:
    return get(cfg.task.behaviour)


def success_radius(cfg: EnvConfig) -> float:
    """m: the robot's centre this close to the source counts as reaching it (the config's, else the task's)."""
    radius = cfg.task.success_radius
    return task_of(cfg).default_success_radius(cfg.sensors) if radius is None else radius


def source_area(cfg: EnvConfig) -> float:
    """m: the radius plots shade around the source (the task's, else the success radius)."""
    area = task_of(cfg).source_area
    return success_radius(cfg) if area is None else area(cfg)


class TaskParams(traced_params("TaskParams", TaskConfig)):
    """The task's traced settings, one field per traced field of `TaskConfig` (add leading axes for a batch):
    success_radius () m; light_sensors (8,) bool, the sensors formula (1)'s L reads; speed_reading () int, where V,
    DV, W_L and W_R come from (an index of `config.SPEED_READINGS`: the command, the encoders or the motion)."""

    __slots__ = ()

    @classmethod
    def from_config(cls, cfg: EnvConfig) -> TaskParams:
        """The success radius resolved first: where the config leaves it unset, the task's default (the registry's)."""
        return cls.of(dataclasses.replace(cfg.task, success_radius=success_radius(cfg)))
