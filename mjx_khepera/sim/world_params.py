"""The traced settings of a world: the numbers of an `EnvConfig` that a study varies, as a pytree of arrays
(`tasks.model_params(cfg)` builds one from a config).

The compiled rollout depends on a config's static part only (`config.static_part`: shapes, the arena's geometry,
episode length); everything marked `traced` in the config reaches it as a `ModelParams` argument. So changing a
lamp's intensity, a noise level, the network family or the success radius never recompiles, and a sweep batches
variants that differ in them along the repeat axis of one program (each episode carries its own params).
Categorical settings become numbers here: booleans, or masks.
"""

from __future__ import annotations

from typing import Any, NamedTuple


class ModelParams(NamedTuple):
    """One world's traced settings (add leading axes for a batch). Units as in the config."""

    max_wheel_speed: Any  # () rad/s
    max_acceleration: Any  # () rad/s^2
    slip_noise: Any  # () fraction
    wedge_rule: Any  # () bool
    ir_table: Any  # (rows, 3) distance (m), reading, noise fraction
    light_table: Any  # (rows, 3) irradiance, reading, noise fraction
    light_intensity: Any  # ()
    light_ambient: Any  # ()
    light_attenuation: Any  # (3,)
    rf_range: Any  # () m
    signal_min: Any  # ()
    signal_max: Any  # ()
    success_radius: Any  # () m
    light_sensor_mask: Any  # (8,) bool, the sensors formula (1)'s L reads
    speed_from_encoders: Any  # () bool
    hidden_tanh: Any  # () bool
    output_tanh: Any  # () bool
    biases: Any  # () bool


# Each field's rank for one world: the axes it keeps beyond a batch's leading ones.
PARAM_RANKS = ModelParams(
    max_wheel_speed=0,
    max_acceleration=0,
    slip_noise=0,
    wedge_rule=0,
    ir_table=2,
    light_table=2,
    light_intensity=0,
    light_ambient=0,
    light_attenuation=1,
    rf_range=0,
    signal_min=0,
    signal_max=0,
    success_radius=0,
    light_sensor_mask=1,
    speed_from_encoders=0,
    hidden_tanh=0,
    output_tanh=0,
    biases=0,
)


def broadcast_params(xp: Any, params: ModelParams, batch_shape: tuple[int, ...]) -> ModelParams:
    """params whose leading shape is a prefix of batch_shape (e.g. () or per repeat), broadcast to it."""

    def expand(x: Any, rank: int) -> Any:
        x = xp.asarray(x)
        lead = x.ndim - rank
        x = x.reshape(x.shape[:lead] + (1,) * (len(batch_shape) - lead) + x.shape[lead:])
        return xp.broadcast_to(x, tuple(batch_shape) + x.shape[len(batch_shape) :])

    return ModelParams(*(expand(x, rank) for x, rank in zip(params, PARAM_RANKS)))
