"""The sections of an experiment beside its world: the optimiser (Table 1, Section III), the paper's tests (Sections
VII and VIII), the outputs and the validity bounds. Each validates its own values, naming the key.
"""

from __future__ import annotations

import dataclasses

from mjx_khepera._src.config.arena import ArenaConfig
from mjx_khepera._src.config.checks import ConfigError, in_range, non_negative

ROBUSTNESS_TESTS = ("start_positions", "obstacles", "moving_source")
START_SAMPLINGS = ("episode", "generation", "run")
TESTED_CONTROLLERS = ("front", "paper", "population")
# Upper bounds on counts, checked at load so that a slip (1e9 for 100) is one line, not a crash hours later. Each is
# far above any study's: the paper runs 100 generations of 30 members, tests 3 and 10 times.
MAX_COUNT = {
    "optimiser.generations": 1_000_000,
    "optimiser.generations_per_call": 10_000,
    "optimiser.refill_rounds_per_call": 1_000,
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


@dataclasses.dataclass(frozen=True)
class OptimiserConfig:
    """Paper Table 1 and Section III: the budget, and the algorithm with its own tunables."""

    algorithm: str = "pde"  # a registered algorithm (mjx_khepera._src.evolution.algorithms): pde, nsga2, es,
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
    # Choice: see results/ablation/earlier.md.
    start_sampling: str = "episode"
    # Generations per device call (evolution.generation.make_generations): one call is a host round trip (launch,
    # loop predicate, the log's fetch), most of a generation's time on a GPU at the paper's batch. Results do not
    # depend on it (tests/experiment/test_pipeline.py); checkpoints, the log and Ctrl-C act between calls.
    # It changes the compiled program (one more compile), so it is not sweepable.
    generations_per_call: int = 1
    # PDE's acceptance "dominates": refill rounds bred and scored in one rollout (pde.breeding.refill), then judged in
    # turn; rounds past the last one needed are scored and thrown away. On a GPU a rollout costs its sequential
    # control steps nearly whatever its batch: 4 rounds a rollout (PDEParams.max_rounds) made a generation 2.2 times
    # faster on one H200. On the CPU the results are those of one round a rollout, bit for bit
    # (tests/pde/test_pde_acceptance.py, tests/evolution/test_acceptance.py); on that GPU a score's last bit can
    # differ (benchmarks/refill_rounds_batched_h200.json). Choice: 4, decided on 50 paired selection repeats a
    # behaviour, whose test success did not move (results/ablation/refill_rounds.md). A resume refuses a value
    # other than its run's. Static, like generations_per_call: not sweepable.
    refill_rounds_per_call: int = 4

    def __hash__(self) -> int:  # params is a dict: hash its sorted items
        parts = tuple((f.name, getattr(self, f.name)) for f in dataclasses.fields(self) if f.name != "params")
        return hash((parts, tuple(sorted(self.params.items()))))

    def validate(self, path: str) -> None:
        for name in ("generations_per_call", "refill_rounds_per_call"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"{path}.{name}: must be an integer >= 1, got {value!r}")
        if not isinstance(self.algorithm, str) or not self.algorithm:
            raise ConfigError(f"{path}.algorithm: name an algorithm, got {self.algorithm!r}")
        if self.start_sampling not in START_SAMPLINGS:
            raise ConfigError(f"{path}.start_sampling: {self.start_sampling!r} is not one of {list(START_SAMPLINGS)}")
        if self.population < 3:
            raise ConfigError(f"{path}.population: at least 3 (differential evolution's three parents), got "
                              f"{self.population}")  # fmt: skip
        for name in ("generations", "repeats", "episodes_per_evaluation"):
            if getattr(self, name) < 1:
                raise ConfigError(f"{path}.{name}: must be >= 1, got {getattr(self, name)}")
        if self.min_hidden < 0:
            raise ConfigError(f"{path}.min_hidden: must be >= 0")
        _at_most(self, path)
        for name, value in self.params.items():
            if not isinstance(value, (bool, int, float, str)):
                raise ConfigError(f"{path}.params.{name}: a number, true/false or a name, got {value!r}")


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
