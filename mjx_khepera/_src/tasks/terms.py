"""The terms of the paper's fitness functions (Section V), per control step, for numpy or jax.numpy.

F_p  = V (1 - sqrt(DV)) (1 - L)                      phototaxis, formula (1): tasks/phototaxis.py
F_RF = (1/T) sum_t (1 - i) S V W_L W_R               RF-localization, formula (2): tasks/rf_localization.py
F_HN = sum_h H_h                                      hidden units used, formula (3): pde.hidden_units_used

Both behaviour scores are accumulated over the robot's life and divided by its length, so an episode's score is
the mean of the per-step value over its control steps (choice: steps, not seconds; the paper's Table 2-3 scores
exceed the per-step bound of its own formulas, so absolute scores cannot be compared with it, success rates and
times can). Readings of the terms (choices, the paper gives only their ranges):
- w_L, w_R in [-1, 1]: each wheel's speed as a fraction of the maximum, as commanded, as the encoders measured
  it, or as the body's motion over the step implies (`task.speed_reading`, traced: `TaskParams.speed_reading`);
- W_L, W_R in [0, 1]: their forward part, clip(w, 0, 1);
- V in [0, 1]: the mean of W_L and W_R (standing still or reversing scores 0);
- DV in [0, 1]: |w_L - w_R| / 2, the algebraic difference of the signed speeds, normalised (clipped at 1);
- i in [0, 1]: the highest IR reading / the table's maximum (the sensors the robot sees, noise included);
- L in [0, 1]: the light sensor with the highest activity, i.e. the lowest reading, over `task.light_sensors`,
  / the table's dark value (brighter -> smaller);
- S in [1, 50]: 1 with no packet, clip(1/r^2, 1, 50) with one (formula (2); 1/r^2 as WbReceiver.cpp).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from mjx_khepera._src.sim.short_axis import max_last, mean_last, min_last
from mjx_khepera._src.sim.world_params import WorldParams

if TYPE_CHECKING:
    from mjx_khepera._src.tasks.base import TaskParams


class StepTerms(NamedTuple):
    """The per-step terms of formulas (1) and (2)."""

    speed: Any  # V
    wheel_difference: Any  # DV
    proximity: Any  # i
    light: Any  # L
    signal: Any  # S
    forward_left: Any  # W_L
    forward_right: Any  # W_R


def step_terms(
    xp: Any,
    command: Any,
    encoders: Any,
    motion: Any,
    ir: Any,
    light: Any,
    signal: Any,
    world: WorldParams,
    task: TaskParams,
) -> StepTerms:
    """Terms from the wheel command, the encoders' speeds and the speeds the body's motion implies (..., 2, about
    [-1, 1]), IR (..., 8), light (..., 8) and RF strength (...), under the world's tables and the task's settings
    (`base.TaskParams`; speed_reading indexes `config.SPEED_READINGS`)."""
    reading = xp.asarray(task.speed_reading)[..., None]
    speeds = xp.where(reading == 1, encoders, xp.where(reading == 2, motion, command))
    forward = xp.clip(speeds, 0.0, 1.0)
    ir_max = max_last(xp, world.ir_table[..., 1])
    dark = world.light_table[..., 0, 1]
    brightest = min_last(xp, xp.where(task.light_sensors, light, np.inf))
    return StepTerms(
        speed=mean_last(xp, forward),
        wheel_difference=xp.clip(xp.abs(speeds[..., 0] - speeds[..., 1]) / 2.0, 0.0, 1.0),
        proximity=xp.clip(max_last(xp, ir) / ir_max, 0.0, 1.0),
        light=xp.clip(brightest / dark, 0.0, 1.0),
        signal=xp.clip(signal, world.signal_min, world.signal_max),
        forward_left=forward[..., 0],
        forward_right=forward[..., 1],
    )
