"""Traced settings as arrays: every `traced` field of a config section becomes one field of its group's NamedTuple
(`config.traced.traced_params`), in the section's order, so a new traced setting is its config field
(`traced(default)`, with an `encode` where its value is not a number) and its use; nothing else is written for it.

The compiled rollout depends on a config's static part only (`config.static_part`: shapes, the arena's geometry,
episode length); the traced settings reach it as arguments. So changing a lamp's intensity or a noise level never
recompiles, and a sweep batches variants that differ in them along the repeat axis of one program. The world's group
is here (`WorldParams`: the robot's and the sensors' fields); the task's and the controller's sit beside their users
(`tasks.base.TaskParams`, `control.network.ControllerParams`); `episode.model_params.ModelParams` holds all three.
"""

from __future__ import annotations

from mjx_khepera._src.config import EnvConfig, RobotConfig, SensorConfig
from mjx_khepera._src.config.traced import traced_params

SECTIONS = {"robot": RobotConfig, "sensors": SensorConfig}  # EnvConfig's sections whose traced fields these are


class WorldParams(traced_params("WorldParams", *SECTIONS.values())):
    """One world's traced robot and sensor settings (add leading axes for a batch), units as in the config:
    max_wheel_speed rad/s, slip_noise fraction, max_acceleration rad/s^2, wedge_rule bool, ir_table and
    light_table (rows, 3), light_intensity, light_ambient, light_attenuation (3,), rf_range m, signal_min/max."""

    __slots__ = ()

    @classmethod
    def from_config(cls, cfg: EnvConfig) -> WorldParams:
        return cls.of(cfg.robot, cfg.sensors)


__all__ = ["SECTIONS", "WorldParams"]
