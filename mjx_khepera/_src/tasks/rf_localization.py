"""RF-localization (paper Sections IV.B and V): an emitter near one wall, behind the robot; 8 IR sensors and the
RF signal in.

Formula (2): F_RF = (1/T) sum_t (1 - i) S V W_L W_R. Inputs (choice): each IR reading over the table's maximum
and the RF signal clipped to S's bound [.., 50] over 50 (0 with no packet). Success (choice): the robot's centre
within the emitter's range, the "signal source area" of Figs 5 and 11.
"""

from __future__ import annotations

from typing import Any

from mjx_khepera._src.config import DEFAULT, EnvConfig, SensorConfig
from mjx_khepera._src.sim.env import Readings
from mjx_khepera._src.sim.short_axis import max_last
from mjx_khepera._src.sim.world_params import WorldParams
from mjx_khepera._src.tasks.base import Task, register
from mjx_khepera._src.tasks.terms import StepTerms


def observe(xp: Any, readings: Readings, params: WorldParams) -> Any:
    """The 8 IR readings over the table's maximum, then the clipped RF signal over its bound."""
    rf = xp.where(readings.rf_received, xp.clip(readings.rf_strength, params.signal_min, params.signal_max), 0.0)
    ir = readings.ir / max_last(xp, params.ir_table[..., 1])[..., None]
    return xp.concatenate([ir, (rf / params.signal_max)[..., None]], axis=-1)


def score(xp: Any, t: StepTerms) -> Any:
    """The summand of formula (2): (1 - i) S V W_L W_R, in [0, 50]."""
    return (1.0 - t.proximity) * t.signal * t.speed * t.forward_left * t.forward_right


def default_env() -> EnvConfig:
    """The paper's RF world: the robot at the centre facing north, the emitter by the south wall behind it."""
    return DEFAULT.env


def default_success_radius(sensors: SensorConfig) -> float:
    return sensors.rf_range


register(
    Task(
        name="rf_localization",
        num_inputs=9,
        observe=observe,
        score=score,
        default_success_radius=default_success_radius,
        default_env=default_env,
        source_label="emitter",
        source_marker="^",
        source_area=lambda cfg: cfg.sensors.rf_range,
    )
)
