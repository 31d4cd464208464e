"""The experiment configuration: the world (`EnvConfig`), the optimiser, the paper's tests and the outputs.

Defaults are the paper's Table 1 and Sections VII-VIII; `DEFAULT` is the embedded default experiment
(`python -m mjx_khepera.run` with no --config): RF-localization at the paper's settings. A config validates its
own values here; `mjx_khepera.experiment.load_experiment` loads it from YAML and checks what needs the task and
algorithm registries.
"""

from __future__ import annotations

import dataclasses
import re
import typing

from mjx_khepera.config.checks import ConfigError, in_range, non_negative
from mjx_khepera.config.schema import ArenaConfig, EnvConfig, ObstacleConfig, TaskConfig, check_episode_steps
from mjx_khepera.config.serialise import apply_overrides, from_dict, to_dict, yaml_text
from mjx_khepera.config.traced import is_traced

ROBUSTNESS_TESTS = ("start_positions", "obstacles", "moving_source")
TEST_SEED_OFFSET = 10_000  # the tests' key is jax.random.key(seed + this), apart from every run's seed
SEED_LIMIT = 2**31  # seeds are int32 keys: a larger one, or a negative one, would alias another seed's key
NAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]{0,99}")
START_SAMPLINGS = ("episode", "generation", "run")
TESTED_CONTROLLERS = ("front", "paper", "population")
HELD_OUT_FROM = 1000  # seeds 0-999 select model choices; 1000 and up are held out (see ExperimentConfig.seed)
# Upper bounds on counts, checked at load so that a slip (1e9 for 100) is one line, not a crash hours later. Each is
# far above any study's: the paper runs 100 generations of 30 members, tests 3 and 10 times.
MAX_COUNT = {
    "optimiser.generations": 1_000_000,
    "optimiser.generations_per_call": 10_000,
    "optimiser.population": 1_000_000,
    "optimiser.repeats": 100_000,
    "optimiser.episodes_per_evaluation": 10_000,
    "evaluation.test_trials": 10_000,
    "evaluation.robustness_trials": 10_000,
    "evaluation.num_trajectories": 1_000,
    "output.checkpoint_every": 1_000_000,
    "output.record_every": 1_000_000,
}


def _at_most(section, path: str) -> None:
    for key, bound in MAX_COUNT.items():
        if key.startswith(path + "."):
            name = key.removeprefix(path + ".")
            if getattr(section, name) > bound:
                raise ConfigError(f"{key}: at most {bound:,}, got {getattr(section, name):,}")


# The two obstacles of Section IV.D / Fig. 5, "positioned to block the most common paths" from the start (CO,
# facing north) to the emitter (south wall). Choice: the paper gives no coordinates; these block the straight
# path south and the route past the right-hand side, leaving gaps a 5.7 cm robot can pass.
PAPER_OBSTACLES = (
    ObstacleConfig(center=(-0.1, -0.15), half_size=(0.12, 0.025)),
    ObstacleConfig(center=(0.2, -0.3), half_size=(0.025, 0.1)),
)


@dataclasses.dataclass(frozen=True)
class OptimiserConfig:
    """Paper Table 1 and Section III: the budget, and the algorithm with its own tunables."""

    algorithm: str = "pde"  # a registered algorithm (mjx_khepera.evolution.algorithms): pde, nsga2, es,
    # weighted_de, evosax_open_es, evosax_cma_es, evosax_snes (the evosax extra)
    generations: int = 100  # Table 1
    population: int = 30  # Table 1
    repeats: int = 10  # Table 1: "Number of Repeated Simulations", run as one batch
    # The algorithm's tunables by name: fields of its defaults NamedTuple (pde: `pde.PDEParams`, crossover_rate
    # 0.7 and mutation_rate 0.01 as Table 1; nsga2: `NSGA2Params`; es: `ESParams`; ...), the rest at their
    # defaults; a choice among names (parent_selection, tournament) by its name. Checked against the algorithm
    # when the experiment is loaded, naming the fields it has.
    params: dict[str, object] = dataclasses.field(default_factory=dict)
    min_hidden: int = 1  # choice: a controller needs a hidden unit (the paper's fronts start at 1), for the
    # initial population and every algorithm's children: pde.PDEParams
    # choice: episodes per genome per generation, fitness averaged (paper: one simulation each)
    episodes_per_evaluation: int = 1
    # Where a random start (env.arena.start: random, the phototaxis setup) is drawn: afresh for every "episode";
    # once per "generation", shared by every member (common random numbers); or once per "run", fixed for all
    # its generations and its tests (the paper's "a Khepera robot is positioned randomly", read literally).
    # Choice: see results/ablation_earlier.md.
    start_sampling: str = "episode"
    # Generations per device call (evolution.generation.make_generations): one call is a host round trip (launch,
    # loop predicate, the log's fetch), most of a generation's time on a GPU at the paper's batch. Results do not
    # depend on it (tests/experiment/test_pipeline.py); checkpoints, the log and Ctrl-C act between calls.
    # It changes the compiled program (one more compile), so it is not sweepable.
    generations_per_call: int = 1

    def __hash__(self) -> int:  # params is a dict: hash its sorted items
        parts = tuple((f.name, getattr(self, f.name)) for f in dataclasses.fields(self) if f.name != "params")
        return hash((parts, tuple(sorted(self.params.items()))))

    def validate(self, path: str) -> None:
        if isinstance(self.generations_per_call, bool) or self.generations_per_call < 1:
            raise ConfigError(f"{path}.generations_per_call: must be an integer >= 1")
        if not isinstance(self.algorithm, str) or not self.algorithm:
            raise ConfigError(f"{path}.algorithm: name an algorithm, got {self.algorithm!r}")
        if self.start_sampling not in START_SAMPLINGS:
            raise ConfigError(f"{path}.start_sampling: {self.start_sampling!r} is not one of {list(START_SAMPLINGS)}")
        for name in ("generations", "population", "repeats", "episodes_per_evaluation"):
            if getattr(self, name) < 1:
                raise ConfigError(f"{path}.{name}: must be >= 1, got {getattr(self, name)}")
        if self.population < 3:
            raise ConfigError(f"{path}.population: differential evolution needs at least 3 members")
        if self.min_hidden < 0:
            raise ConfigError(f"{path}.min_hidden: must be >= 0")
        _at_most(self, path)
        for name, value in self.params.items():
            if not isinstance(value, (bool, int, float, str)):
                raise ConfigError(f"{path}.params.{name}: a number, true/false or a name, got {value!r}")


# The flat optimiser keys of earlier configs (every config.json written before `optimiser.params`), as the
# built-in algorithms' params fields; a flat key the run's algorithm does not use is dropped (it was ignored).
# nsga2_weight_bound B stands for NSGA2Params low = -B, high = B.
_ES_FAMILY = ("es", "evosax_open_es", "evosax_cma_es", "evosax_snes")
LEGACY_PARAMS = {
    "crossover_rate": {"pde": "crossover_rate", "weighted_de": "crossover_rate"},
    "mutation_rate": {"pde": "mutation_rate", "weighted_de": "mutation_rate"},
    "max_parent_fraction": {"pde": "max_parent_fraction", "weighted_de": "elite_fraction"},
    "parent_selection": {"pde": "parent_selection"},
    "hidden_weight": {"weighted_de": "weight"},
    "es_sigma": dict.fromkeys(_ES_FAMILY, "sigma"),
    "es_learning_rate": dict.fromkeys(_ES_FAMILY, "learning_rate"),
    "es_weight_decay": {"es": "weight_decay"},
    "nsga2_weight_bound": {"nsga2": "low, high"},
    "nsga2_crossover_prob": {"nsga2": "crossover_prob"},
    "nsga2_crossover_eta": {"nsga2": "crossover_eta"},
    "nsga2_mutation_eta": {"nsga2": "mutation_eta"},
    "nsga2_tournament": {"nsga2": "tournament"},
}


def migrate(data: dict) -> dict:
    """Plain config data with every flat optimiser key of earlier configs (and of sweep entries, as
    "optimiser.KEY") moved under optimiser.params, as the algorithm's field, and without earlier configs' fixed
    validity.max_penetration_m (3 mm; the bound is now validity.max_penetration_steps of the run's drive)."""
    validity = data.get("validity")
    if isinstance(validity, dict) and "max_penetration_m" in validity:
        data = {**data, "validity": {k: v for k, v in validity.items() if k != "max_penetration_m"}}
    optimiser = data.get("optimiser")
    if not isinstance(optimiser, dict):
        return data
    algorithm = optimiser.get("algorithm", OptimiserConfig.algorithm)
    params = optimiser.get("params", {})
    if set(optimiser) & set(LEGACY_PARAMS) and isinstance(params, dict):
        params = dict(params)
        for old in [key for key in optimiser if key in LEGACY_PARAMS]:
            _move(old, optimiser[old], algorithm, params)
        optimiser = {k: v for k, v in optimiser.items() if k not in LEGACY_PARAMS} | {"params": params}
    sweep = data.get("sweep")
    if isinstance(sweep, (list, tuple)):
        sweep = [_migrate_entry(entry, algorithm) if isinstance(entry, dict) else entry for entry in sweep]
    return {**data, "optimiser": optimiser} | ({"sweep": sweep} if "sweep" in data else {})


def _migrate_entry(entry: dict, algorithm: str) -> dict:
    out, params = {}, {}
    for key, value in entry.items():
        old = key.removeprefix("optimiser.")
        if old in LEGACY_PARAMS and key != old:
            _move(old, value, algorithm, params)
        else:
            out[key] = value
    return out | {f"optimiser.params.{name}": value for name, value in params.items()}


def _move(old: str, value: object, algorithm: str, params: dict) -> None:
    new = LEGACY_PARAMS[old].get(algorithm)
    if new is None:
        return
    if new == "low, high":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"optimiser.{old}: a number (now optimiser.params.low and high), got {value!r}")
        moved = {"low": -value, "high": value}
    else:
        moved = {new: value}
    for name, v in moved.items():
        if name in params and params[name] != v:
            raise ConfigError(
                f"optimiser.{old}: the old name of optimiser.params.{name}, which is set too; keep that one"
            )
        params[name] = v


@dataclasses.dataclass(frozen=True)
class EvaluationConfig:
    """The paper's tests of the evolved Pareto controllers (Sections VII and VIII).

    Success: the robot's centre comes within `env.task.success_radius` of the source (for RF, by default, the
    emitter's 0.3 m range: the "signal source area"). Time taken: the first such moment, in seconds from the
    start of the episode, averaged over the successful episodes only (a failure has no time).
    """

    test_trials: int = 3  # Section VII: "tested ... for three times" in the evolution environment
    robustness_trials: int = 10  # Section VIII: "for 10 times" per environment
    robustness: tuple[str, ...] = ROBUSTNESS_TESTS  # which robustness tests to run
    start_positions: tuple[str, ...] = ("TL", "TR", "BL", "BR", "CO")  # Table 6
    obstacle_shift_m: float = 0.05  # Table 7: X+-0.05, Z+-0.05
    moving_source: tuple[str, ...] = ("TL", "TR", "BR", "BL", "CO")  # Table 8, in this order
    moving_source_period_s: float = 60.0  # Table 8: 60 s at each position, 300 s in all
    num_trajectories: int = 6  # controllers whose test paths are plotted (Figs 10, 11, 13, 15, 17)
    # Which controllers the headline tables test ("readings" of "all Pareto controllers generated", Table 4's
    # title). Every run tests all three in one program and reports each (summary.json `readings`):
    # - "front": each run's final Pareto front (Pareto dominance; one member per objective vector);
    # - "paper": the paper's own definition (Section III, step 3.2: "a solution is considered as non-dominated
    #   if it is optimal in at least one objective"): each run's fittest member(s) and every member with the
    #   fewest hidden units; ties all count, duplicates too (each is a generated controller);
    # - "population": every member of each run's final population.
    # Choice: "paper", from the paper's denominators. Table 4's rates are multiples of 1/81 and 1/27 (74.07 =
    # 60/81, 97.53 = 79/81): 27 and 9 controllers tested 3 times, varying by run. A front of 1-3 controllers gives
    # steps of 1/3-1/9, a population of 30 steps of 1/90; the paper's set gives 7-28 controllers a run, 21-84
    # episodes, the paper's 27 and 81 inside that range (results/README.md). The robustness Tables 6-8 test "the
    # best evolved controllers" (multiples of 1/90): the same reading by default.
    test_controllers: str = "paper"
    robustness_controllers: str = "paper"
    # s: an episode also counts as "stayed" when the robot spent at least this long inside the success radius
    # (a stricter success test, reported beside the paper's entering one; choice: 5 s of the 60).
    stay_s: float = 5.0

    def validate(self, path: str, arena: ArenaConfig) -> None:
        for name in ("test_trials", "robustness_trials"):
            if getattr(self, name) < 1:
                raise ConfigError(f"{path}.{name}: must be >= 1")
        for name in self.robustness:
            if name not in ROBUSTNESS_TESTS:
                raise ConfigError(f"{path}.robustness: {name!r} is not one of {list(ROBUSTNESS_TESTS)}")
        for name in self.start_positions:
            if name not in arena.start_poses:
                raise ConfigError(f"{path}.start_positions: {name!r} is not one of {sorted(arena.start_poses)}")
        for name in self.moving_source:
            if name not in arena.source_spots:
                raise ConfigError(f"{path}.moving_source: {name!r} is not one of {sorted(arena.source_spots)}")
        if not 0.0 <= self.obstacle_shift_m < arena.half:
            raise ConfigError(f"{path}.obstacle_shift_m: must be in [0, {arena.half})")
        if not 0 < self.moving_source_period_s < float("inf"):
            raise ConfigError(f"{path}.moving_source_period_s: must be a positive number")
        for name in ("test_controllers", "robustness_controllers"):
            if getattr(self, name) not in TESTED_CONTROLLERS:
                raise ConfigError(f"{path}.{name}: {getattr(self, name)!r} is not one of {list(TESTED_CONTROLLERS)}")
        if self.num_trajectories < 0:
            raise ConfigError(f"{path}.num_trajectories: must be >= 0")
        _at_most(self, path)
        if not 0 <= self.stay_s < float("inf"):
            raise ConfigError(f"{path}.stay_s: must be a number >= 0, got {self.stay_s}")
        for name in ("start_positions", "moving_source"):  # the tests index these lists
            if name in self.robustness and not getattr(self, name):
                raise ConfigError(
                    f"{path}.{name}: empty while the {name} test is on; name at least one spot, or leave "
                    f"{name} out of {path}.robustness"
                )


@dataclasses.dataclass(frozen=True)
class OutputConfig:
    checkpoint_every: int = 10  # generations between checkpoints
    record_every: int = 8  # control steps between trajectory samples in the plotted tests

    def validate(self, path: str) -> None:
        for name in ("checkpoint_every", "record_every"):
            if getattr(self, name) < 1:
                raise ConfigError(f"{path}.{name}: must be >= 1")
        _at_most(self, path)


@dataclasses.dataclass(frozen=True)
class ValidityConfig:
    """When a finished run counts as failed: it then says why (terminal, summary.json's `validity`, the top of
    report.md) and `python -m mjx_khepera.run` exits with code 3."""

    max_diverged_fraction: float = 0.01  # of the evolution's member evaluations, and of the test episodes
    # How deep the body may go into a wall or obstacle in the recorded test paths (and in python -m
    # mjx_khepera.sanity), in steps' advances (`step_advance_m`: 2.8 mm at the 2006 world's drive). Webots moves a
    # kinematic robot once a step by the average of its contacts' pushes, so a robot driving into a corner settles
    # up to one advance inside each wall (tests/sim/test_kinematics.py). Measured, the second: a robot held by the
    # wedge rule at the mouth of a gap narrower than its body sits up to one advance inside the obstacle's corner,
    # whose push alone then moves it diagonally into the wall beside it, a contact the one pass does not see: 3.24 mm
    # into the south wall at Table 7's X-0.05 gap (results/heldout.md). Two advances allow both; a robot going
    # through a box is a body radius (28.5 mm) deep.
    max_penetration_steps: float = 2.0
    min_test_episodes: int = 1  # a rate over no episode means nothing

    def validate(self, path: str) -> None:
        in_range(self.max_diverged_fraction, 0.0, 1.0, f"{path}.max_diverged_fraction")
        non_negative(self.max_penetration_steps, f"{path}.max_penetration_steps")
        if isinstance(self.min_test_episodes, bool) or self.min_test_episodes < 0:
            raise ConfigError(f"{path}.min_test_episodes: must be >= 0")


@dataclasses.dataclass(frozen=True)
class ExperimentConfig:
    name: str = "rf_localization"  # one plain name: letters, digits, - _ . (it names the folder under runs/)
    # Repeat r runs seed + r. Seeds below HELD_OUT_FROM are selection seeds (every model choice is made on them:
    # results/ablation_earlier.md, results/ablation_notes.md); the figures a reader meets come from held-out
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
