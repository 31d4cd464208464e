"""Phototaxis (paper Sections IV.A and V): a lamp at one corner, the robot placed randomly, 8 light sensors in.

Formula (1): F_p = V (1 - sqrt(DV)) (1 - L). Inputs: each light reading over the table's dark value (choice:
normalised to [0, ~1]; 1 dark). Success (choice, the paper defines none): the robot's centre within 0.15 m of the
lamp.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from mjx_khepera._src.config import DEFAULT, EnvConfig, SensorConfig
from mjx_khepera._src.sim.env import Readings
from mjx_khepera._src.sim.short_axis import max_last
from mjx_khepera._src.sim.world_params import WorldParams
from mjx_khepera._src.tasks.base import Task, register
from mjx_khepera._src.tasks.terms import StepTerms

SUCCESS_RADIUS = 0.15  # m (choice)
# The lamp (choice, results/ablation.md's acceptance study): 1/d fall-off at intensity 0.05, the light table saturating
# 0.25 m away; the paper gives neither (configs/phototaxis.yaml).
LAMP_ATTENUATION, LAMP_INTENSITY = (0.0, 1.0, 0.0), 0.05


def observe(xp: Any, readings: Readings, params: WorldParams) -> Any:
    """The 8 light readings over the table's dark value."""
    return readings.light / max_last(xp, params.light_table[..., 1])[..., None]


def score(xp: Any, t: StepTerms) -> Any:
    """Formula (1): V (1 - sqrt(DV)) (1 - L), in [0, 1]."""
    return t.speed * (1.0 - xp.sqrt(t.wheel_difference)) * (1.0 - t.light)


def default_env() -> EnvConfig:
    """The paper's phototaxis world: the lamp in the top-right corner, random starts (configs/phototaxis.yaml)."""
    env = DEFAULT.env
    arena = dataclasses.replace(env.arena, start="random", source=("TR_CORNER",))
    task = dataclasses.replace(env.task, behaviour="phototaxis", success_radius=SUCCESS_RADIUS)
    sensors = dataclasses.replace(env.sensors, light_attenuation=LAMP_ATTENUATION, light_intensity=LAMP_INTENSITY)
    return dataclasses.replace(env, arena=arena, task=task, sensors=sensors)


def default_success_radius(sensors: SensorConfig) -> float:
    return SUCCESS_RADIUS


register(
    Task(
        name="phototaxis",
        num_inputs=8,
        observe=observe,
        score=score,
        default_success_radius=default_success_radius,
        default_env=default_env,
        source_label="lamp",
        source_marker="*",
    )
)
