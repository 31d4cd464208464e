"""Loading an experiment: YAML (or the embedded default) with `a.b=value` overrides, validated, then checked
against what only the registries know (tasks, algorithms), all before anything is compiled."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from mjx_khepera._src.config import (
    DEFAULT,
    ConfigError,
    ExperimentConfig,
    apply_overrides,
    read_yaml,
    to_dict,
    variants,
    with_defaults,
)
from mjx_khepera._src.config.serialise import EXAMPLE
from mjx_khepera._src.evolution import algorithms
from mjx_khepera._src.files import special_file
from mjx_khepera._src.tasks import get as get_task
from mjx_khepera._src.tasks import success_radius


def load_experiment(path: str | Path | None = None, overrides: list[str] | None = None) -> ExperimentConfig:
    """The experiment from a YAML file (or the embedded default) with `a.b=value` overrides (a list of strings),
    validated."""
    if path is not None and not isinstance(path, (str, Path)):
        raise TypeError(f"load_experiment: path must be a file name (str or Path) or None, got {type(path).__name__}")
    if overrides is not None and not isinstance(overrides, (list, tuple)):
        raise TypeError(
            f"load_experiment: overrides must be a list of 'KEY=VALUE' strings, e.g. [{EXAMPLE!r}], got "
            f"{type(overrides).__name__} {overrides!r}"[:200]
        )
    if path is not None and special_file(path):
        raise ConfigError(f"--config {path}: is {special_file(path)}, not a YAML file (configs/*.yaml)")
    data = read_yaml(path) if path is not None else to_dict(DEFAULT)
    return check(with_defaults(apply_overrides(data, overrides or [])))


def check(cfg: ExperimentConfig) -> ExperimentConfig:
    """The checks a config cannot make alone: its task and algorithm are registered and can run it, and no tested
    start pose lies inside the success zone (it would count as a success before the test). Every sweep variant
    is checked, naming its entry. Returned with every param of its algorithm spelled out in optimiser.params, so
    config.json says what ran whatever later defaults."""
    if not isinstance(cfg, ExperimentConfig):
        raise TypeError(f"check: cfg must be an ExperimentConfig (mjx_khepera.load_experiment(PATH) makes one), "
                        f"got {type(cfg).__name__} {cfg!r:.60}")  # fmt: skip
    for i, variant in enumerate(variants(cfg)):
        try:
            get_task(variant.env.task.behaviour)
            algorithms.get(variant.optimiser.algorithm).params(variant.optimiser)  # checks its params too
            _check_starts_outside_success_zone(variant)
        except ConfigError as error:
            raise ConfigError(f"config.sweep[{i}]: {error}" if cfg.sweep else str(error)) from None
    entry = algorithms.get(cfg.optimiser.algorithm)
    params = entry.named(entry.params(cfg.optimiser))
    return dataclasses.replace(cfg, optimiser=dataclasses.replace(cfg.optimiser, params=params))


def _check_starts_outside_success_zone(cfg: ExperimentConfig) -> None:
    arena, radius = cfg.env.arena, success_radius(cfg.env)
    sx, sy = arena.source_spots[arena.source[0]]
    for name in sorted(set(cfg.evaluation.start_positions) | ({arena.start} - {"random"})):
        x, y, _ = arena.start_poses[name]
        if (x - sx) ** 2 + (y - sy) ** 2 <= radius**2:
            raise ConfigError(
                f"env.arena.start_poses.{name}: lies within the success radius ({radius:g} m) of the source "
                f"{arena.source[0]}; move the pose or the source, or leave it out of evaluation.start_positions"
            )
