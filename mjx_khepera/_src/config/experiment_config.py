"""The experiment configuration: the world (`EnvConfig`) and the sections of a run (`experiment_sections`: the
optimiser, the paper's tests, the outputs, the validity bounds), checked together, and the experiments a sweep
makes of it (`variants`).

Defaults are the paper's Table 1 and Sections VII-VIII; `DEFAULT` is the embedded default experiment
(`python -m mjx_khepera.run` with no --config): RF-localization at the paper's settings. A config validates its
own values here (an earlier config's keys are read as today's: `migrate`); `mjx_khepera._src.experiment.load_experiment`
loads it from YAML and checks what needs the task and algorithm registries.
"""

from __future__ import annotations

import dataclasses
import re
import typing

from mjx_khepera._src.config.arena import ArenaConfig, ObstacleConfig
from mjx_khepera._src.config.checks import ConfigError
from mjx_khepera._src.config.experiment_sections import (
    EvaluationConfig,
    OptimiserConfig,
    OutputConfig,
    ValidityConfig,
)
from mjx_khepera._src.config.migrate import migrate
from mjx_khepera._src.config.schema import EnvConfig, TaskConfig, check_episode_steps
from mjx_khepera._src.config.serialise import apply_overrides, from_dict, to_dict, yaml_text
from mjx_khepera._src.config.traced import is_traced

TEST_SEED_OFFSET = 10_000  # the tests' key is jax.random.key(seed + this), apart from every run's seed
SEED_LIMIT = 2**31  # seeds are int32 keys: a larger one, or a negative one, would alias another seed's key
NAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]{0,99}")
HELD_OUT_FROM = 1000  # seeds 0-999 select model choices; 1000 and up are held out (see ExperimentConfig.seed)

# The two obstacles of Section IV.D / Fig. 5, "positioned to block the most common paths" from the start (CO,
# facing north) to the emitter (south wall). Choice: the paper gives no coordinates; these block the straight
# path south and the route past the right-hand side, leaving gaps a 5.7 cm robot can pass.
PAPER_OBSTACLES = (
    ObstacleConfig(center=(-0.1, -0.15), half_size=(0.12, 0.025)),
    ObstacleConfig(center=(0.2, -0.3), half_size=(0.025, 0.1)),
)


@dataclasses.dataclass(frozen=True)
class ExperimentConfig:
    name: str = "rf_localization"  # one plain name: letters, digits, - _ . (it names the folder under runs/)
    # Repeat r runs seed + r. Seeds below HELD_OUT_FROM are selection seeds (every model choice is made on them:
    # results/ablation/earlier.md, results/ablation/notes.md); the figures a reader meets come from held-out
    # seeds, which chose nothing.
    # 0 <= seed and seed + max(optimiser.repeats - 1, TEST_SEED_OFFSET) < 2**31: the tests run with seed + 10 000,
    # and every key must be a distinct non-negative int32.
    seed: int = 2000
    devices: int = 0  # local devices the batch is split across (0: all of them); results do not depend on it
    # Several experiments in one compiled run: each entry overrides sweepable keys (`sweepable_keys`: the seed,
    # the optimiser's tunables and every traced env setting), e.g. [{optimiser.params.crossover_rate: 0.5},
    # {env.controller.hidden_activation: tanh, env.sensors.light_intensity: 0.1}]; each variant has
    # optimiser.repeats repeats (seeds seed + r, so variants are paired by their initial populations unless a
    # variant sets its own seed), batched along the repeat axis.
    sweep: tuple[dict[str, object], ...] = ()
    env: EnvConfig = EnvConfig(
        arena=ArenaConfig(obstacles=PAPER_OBSTACLES, start="CO", source=("S_WALL",)),
        task=TaskConfig(behaviour="rf_localization"),
    )
    optimiser: OptimiserConfig = OptimiserConfig()
    evaluation: EvaluationConfig = EvaluationConfig()
    output: OutputConfig = OutputConfig()
    validity: ValidityConfig = ValidityConfig()

    def __hash__(self) -> int:  # sweep holds dicts: hash their sorted items
        sweep = tuple(tuple(sorted(v.items())) for v in self.sweep)
        parts = (self.name, self.seed, self.devices, sweep, self.env, self.optimiser, self.evaluation, self.output)
        return hash((*parts, self.validity))

    @property
    def behaviour(self) -> str:
        return self.env.task.behaviour

    def validate(self) -> ExperimentConfig:
        self.env.validate("env")
        self.optimiser.validate("optimiser")
        self.evaluation.validate("evaluation", self.env.arena)
        self.output.validate("output")
        self.validity.validate("validity")
        if self.devices < 0:
            raise ConfigError("config.devices: must be >= 0 (0 = all local devices)")
        self._check_name_and_seed()
        if self.optimiser.min_hidden > self.env.controller.num_hidden:
            raise ConfigError(
                f"optimiser.min_hidden: {self.optimiser.min_hidden} is more than env.controller.num_hidden "
                f"({self.env.controller.num_hidden})"
            )
        period = self.env.sim.control_period
        if "moving_source" in self.evaluation.robustness and self.evaluation.moving_source_period_s < period:
            raise ConfigError(
                f"evaluation.moving_source_period_s: shorter than one control period (env.sim.control_period "
                f"{period:g} s)"
            )
        if "moving_source" in self.evaluation.robustness:  # its one episode visits every spot in turn
            moving = moving_source_config(self).env.sim
            where = "evaluation.moving_source_period_s (the moving source's episode, every spot in turn)"
            check_episode_steps(moving.episode_s, moving.timestep, where)
        if len(self.env.arena.source) != 1:
            raise ConfigError("env.arena.source: evolution uses a static source (one spot); moving sources are tests")
        self._check_starts_clear_of_obstacles()
        self._check_sources_clear_of_obstacles()
        sweepable = sweepable_keys()
        for i, variant in enumerate(self.sweep):
            if not isinstance(variant, dict) or not variant:
                raise ConfigError(f"config.sweep[{i}]: a mapping of key: value overrides, got {variant!r}")
            unknown = sorted(k for k in set(variant) - set(sweepable) if not str(k).startswith(SWEEPABLE_PARAMS))
            if unknown:
                raise ConfigError(
                    f"config.sweep[{i}]: {unknown} cannot be swept (it changes the compiled program); sweepable: "
                    f"seed, optimiser tunables and the traced env settings, e.g. {sweepable[:6]} (see sweepable_keys)"
                )
            if variant in self.sweep[:i]:  # the same runs twice would count as twice the evidence
                raise ConfigError(f"config.sweep[{i}]: the same as sweep[{self.sweep.index(variant)}] ({variant})")
        variants(self)  # each variant is built and validated, naming the entry
        return self

    def _check_name_and_seed(self) -> None:
        """The name makes a folder's name (runs/NAME-...): one plain name. Every key the run derives from the
        seed (repeat r: seed + r; the tests: seed + TEST_SEED_OFFSET) must be a distinct non-negative int32."""
        if not (isinstance(self.name, str) and NAME.fullmatch(self.name)):
            raise ConfigError(
                f"config.name: {self.name!r} is not one plain name (letters, digits, - _ ., at most 100, not "
                "starting with a dot); it names the run's folder under runs/"
            )
        largest = max(self.optimiser.repeats - 1, TEST_SEED_OFFSET)
        if not 0 <= self.seed < SEED_LIMIT - largest:
            raise ConfigError(
                f"config.seed: must be in [0, {SEED_LIMIT - largest - 1}] (seed + {largest}, the largest offset "
                f"used, must stay below 2**31), got {self.seed}"
            )

    def _check_starts_clear_of_obstacles(self) -> None:
        """No tested start pose may overlap an obstacle, in place or shifted (the robot would start inside it)."""
        arena, shift, radius = self.env.arena, self.evaluation.obstacle_shift_m, self.env.robot.body_radius
        offsets = [(0.0, 0.0), (shift, 0.0), (-shift, 0.0), (0.0, shift), (0.0, -shift)]
        for name in set(self.evaluation.start_positions) | ({arena.start} - {"random"}):
            x, y, _ = arena.start_poses[name]
            for i, o in enumerate(arena.obstacles):
                for dx, dy in offsets:
                    gap_x = max(abs(x - o.center[0] - dx) - o.half_size[0], 0.0)
                    gap_y = max(abs(y - o.center[1] - dy) - o.half_size[1], 0.0)
                    if (gap_x**2 + gap_y**2) ** 0.5 < radius:
                        raise ConfigError(
                            f"env.arena.obstacles[{i}]: start pose {name} overlaps it (shifted by "
                            f"({dx:+g}, {dy:+g}) m); move the obstacle or the start pose"
                        )

    def _check_sources_clear_of_obstacles(self) -> None:
        """The source may not lie under an obstacle, in place or shifted (in Table 7's worlds no robot could reach
        it: every episode would fail)."""
        arena, shift = self.env.arena, self.evaluation.obstacle_shift_m
        offsets = [(0.0, 0.0), (shift, 0.0), (-shift, 0.0), (0.0, shift), (0.0, -shift)]
        for name in arena.source:
            x, y = arena.source_spots[name]
            for i, o in enumerate(arena.obstacles):
                for dx, dy in offsets:
                    if abs(x - o.center[0] - dx) <= o.half_size[0] and abs(y - o.center[1] - dy) <= o.half_size[1]:
                        raise ConfigError(
                            f"env.arena.obstacles[{i}]: covers the source {name} (shifted by ({dx:+g}, {dy:+g}) m), "
                            "where no robot can reach it; move the obstacle or the source"
                        )


DEFAULT = ExperimentConfig()


def shift_names(shift: float) -> dict[str, tuple[float, float]]:
    """Table 7's variants as (dx, dy) in our frame."""
    return {
        "original": (0.0, 0.0),
        f"X+{shift:g}": (0.0, shift),
        f"X-{shift:g}": (0.0, -shift),
        f"Z+{shift:g}": (-shift, 0.0),
        f"Z-{shift:g}": (shift, 0.0),
    }


def moving_source_config(cfg: ExperimentConfig) -> ExperimentConfig:
    """The 300 s episode of Table 8 with the source's schedule."""
    ev = cfg.evaluation
    arena = dataclasses.replace(cfg.env.arena, source=ev.moving_source, source_period_s=ev.moving_source_period_s)
    sim = dataclasses.replace(cfg.env.sim, episode_s=ev.moving_source_period_s * len(ev.moving_source))
    return dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, arena=arena, sim=sim))


def with_defaults(data: dict) -> ExperimentConfig:
    """The experiment from plain data (a YAML file's, overrides applied) over `DEFAULT`, validated."""
    return from_dict(ExperimentConfig, _merge(to_dict(DEFAULT), migrate(data)), "config").validate()


def _merge(base: dict, update: dict) -> dict:
    """`update` over `base`, recursively for mappings; unknown keys are kept so that from_dict names them."""
    out = dict(base)
    for key, value in update.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            out[key] = _merge(base[key], value)
        else:
            out[key] = value
    return out


# The optimiser settings a sweep may vary beside the algorithm's params: the evaluation's episodes (padded to the
# largest) and start sampling, which only change the batch's data, and min_hidden (traced in every params).
SWEEPABLE_OPTIMISER = ("min_hidden", "episodes_per_evaluation", "start_sampling")
SWEEPABLE_PARAMS = "optimiser.params."  # any field of the algorithm's params: all traced


def sweepable_keys() -> list[str]:
    """Every key a sweep entry may set beside the algorithm's params (`SWEEPABLE_PARAMS`): the seed, the optimiser's
    tunables and every traced env setting."""
    keys = ["seed"] + [f"optimiser.{name}" for name in SWEEPABLE_OPTIMISER]
    for name, section in typing.get_type_hints(EnvConfig).items():
        keys += [f"env.{name}.{f.name}" for f in dataclasses.fields(section) if is_traced(f)]
    return keys


def variants(cfg: ExperimentConfig) -> list[ExperimentConfig]:
    """The experiments a config runs: itself, or one per sweep entry (each without a sweep), validated."""
    if not cfg.sweep:
        return [cfg]
    base = {k: v for k, v in to_dict(cfg).items() if k != "sweep"}
    out = []
    for i, overrides in enumerate(cfg.sweep):
        data = apply_overrides(base, [f"{key}={yaml_text(value)}" for key, value in overrides.items()])
        try:
            out.append(from_dict(ExperimentConfig, data, "config").validate())
        except ConfigError as error:
            raise ConfigError(f"config.sweep[{i}]: {error}") from None
    return out


def step_advance_m(env: EnvConfig) -> float:
    """m: the farthest one physics step moves the robot: max wheel speed x wheel radius x time step x (1 + slip)."""
    robot = env.robot
    return robot.max_wheel_speed * robot.wheel_radius * env.sim.timestep * (1.0 + robot.slip_noise)


def penetration_bound_m(cfg: ExperimentConfig) -> float:
    """m: validity.max_penetration_steps advances at the fastest drive of the run (of its sweep's variants)."""
    return cfg.validity.max_penetration_steps * max(step_advance_m(v.env) for v in variants(cfg))
