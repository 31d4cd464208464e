"""Configuration: typed, frozen dataclasses with every paper and Webots figure named and sourced.

- `schema`: the world (`EnvConfig` and its sections); `experiment_sections`: the optimiser, the tests, the
  outputs, the validity bounds; `experiment_config`: the experiment (`ExperimentConfig`), its sweep's variants;
- `traced`: which fields are inputs of the compiled programs (`static_part`);
- `serialise`: YAML and `--set a.b=value` overrides; `migrate`: earlier configs' keys as today's; `checks`:
  validators that name the key (`ConfigError`).
"""

from mjx_khepera._src.config.arena import DEFAULT_SOURCE_SPOTS, DEFAULT_START_POSES, ArenaConfig, ObstacleConfig
from mjx_khepera._src.config.checks import ConfigError
from mjx_khepera._src.config.experiment_config import (
    DEFAULT,
    HELD_OUT_FROM,
    PAPER_OBSTACLES,
    TEST_SEED_OFFSET,
    ExperimentConfig,
    moving_source_config,
    penetration_bound_m,
    shift_names,
    step_advance_m,
    sweepable_keys,
    variants,
    with_defaults,
)
from mjx_khepera._src.config.experiment_sections import (
    ROBUSTNESS_TESTS,
    START_SAMPLINGS,
    TESTED_CONTROLLERS,
    EvaluationConfig,
    OptimiserConfig,
    OutputConfig,
    ValidityConfig,
)
from mjx_khepera._src.config.schema import (
    ALL_SENSORS,
    KHEPERA_IR_TABLE,
    KHEPERA_LIGHT_TABLE,
    WEBOTS_SENSOR_POSES,
    ControllerConfig,
    EnvConfig,
    RobotConfig,
    SensorConfig,
    SimConfig,
    TaskConfig,
)
from mjx_khepera._src.config.serialise import apply_overrides, from_dict, read_yaml, to_dict
from mjx_khepera._src.config.traced import Traced, is_static_part, is_traced, static_part, traced

__all__ = [
    "ALL_SENSORS",
    "DEFAULT",
    "DEFAULT_SOURCE_SPOTS",
    "DEFAULT_START_POSES",
    "HELD_OUT_FROM",
    "KHEPERA_IR_TABLE",
    "KHEPERA_LIGHT_TABLE",
    "PAPER_OBSTACLES",
    "ROBUSTNESS_TESTS",
    "START_SAMPLINGS",
    "TEST_SEED_OFFSET",
    "TESTED_CONTROLLERS",
    "WEBOTS_SENSOR_POSES",
    "ArenaConfig",
    "ConfigError",
    "ControllerConfig",
    "EnvConfig",
    "EvaluationConfig",
    "ExperimentConfig",
    "ObstacleConfig",
    "OptimiserConfig",
    "OutputConfig",
    "RobotConfig",
    "SensorConfig",
    "SimConfig",
    "TaskConfig",
    "ValidityConfig",
    "Traced",
    "apply_overrides",
    "from_dict",
    "is_static_part",
    "is_traced",
    "read_yaml",
    "static_part",
    "sweepable_keys",
    "to_dict",
    "traced",
    "moving_source_config",
    "penetration_bound_m",
    "step_advance_m",
    "shift_names",
    "variants",
    "with_defaults",
]
