"""The world's traced settings: every `traced` field of the robot's and the sensors' configs (`RobotConfig`,
`SensorConfig`), as arrays, one `WorldParams` field each, in the configs' order.

The compiled rollout depends on a config's static part only (`config.static_part`: shapes, the arena's geometry,
episode length); the traced settings reach it as arguments. So changing a lamp's intensity or a noise level never
recompiles, and a sweep batches variants that differ in them along the repeat axis of one program. A new traced
robot or sensor setting is its config field (`traced(default)`) and its use: this module derives the rest.
The controller's and the task's traced settings sit beside their users (`control.network.ControllerParams`,
`tasks.base.TaskParams`); `episode.model_params.ModelParams` holds all three.
"""

from __future__ import annotations

import dataclasses
from typing import Any, NamedTuple

import numpy as np

from mjx_khepera.config import EnvConfig, RobotConfig, SensorConfig, is_traced

SECTIONS = {"robot": RobotConfig, "sensors": SensorConfig}  # EnvConfig's sections whose traced fields these are


def traced_names(section: type) -> list[str]:
    return [f.name for f in dataclasses.fields(section) if is_traced(f)]


class WorldParams(NamedTuple("WorldParams", [(n, Any) for s in SECTIONS.values() for n in traced_names(s)])):
    """One world's traced robot and sensor settings (add leading axes for a batch), units as in the config:
    max_wheel_speed rad/s, slip_noise fraction, max_acceleration rad/s^2, wedge_rule bool, ir_table and
    light_table (rows, 3), light_intensity, light_ambient, light_attenuation (3,), rf_range m, signal_min/max."""

    __slots__ = ()

    @classmethod
    def from_config(cls, cfg: EnvConfig) -> WorldParams:
        """float32 numpy arrays (bool for a bool setting) of the config's values."""
        values = {}
        for attribute, section in SECTIONS.items():
            for name in traced_names(section):
                value = getattr(getattr(cfg, attribute), name)
                values[name] = np.asarray(value) if isinstance(value, bool) else np.asarray(value, np.float32)
        return cls(**values)
