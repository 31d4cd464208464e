"""A run's results as typed values, one tree (`Summary`): what `experiment.assess` and the pipeline make and what
every report, table and study reads (Chin & Teo 2008, Tables 2-8, Figs 10-17). summary.json, replay.json and
controllers.csv are these values written out and read back in one place (`reporting.result_files`).

Every value is frozen. A figure that does not exist is None: the success rate of no episode, the time taken
without a success, the fitness of a diverged member.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, NamedTuple

if TYPE_CHECKING:  # the types alone: importing this module stays light (no JAX, no MuJoCo)
    import numpy as np

    from mjx_khepera._src.config import ExperimentConfig
    from mjx_khepera._src.sim.arena import World

frozen = dataclasses.dataclass(frozen=True)
TESTS = "tests"  # the test family of Tables 4/5 (the evolution environment), beside the robustness families


@frozen
class Rate:
    """A set of test episodes, one cell of Tables 4-8: how many reached the source, how fast."""

    success_rate: float | None  # %: episodes that reached the source (None: no episode)
    time_taken_s: float | None  # the first reach, averaged over the successes (None: no success)
    episodes: int
    successes: int
    diverged: int  # episodes whose world diverged (each a failure)
    stayed_rate: float | None = None  # %: episodes that stayed evaluation.stay_s inside (not for a moving source)
    period_s: tuple[float, float] | None = None  # the moving source's period at this spot (Table 8)


@frozen
class RunRate:
    """Table 4/5's row: one run's tested controllers in the evolution environment."""

    run: int  # from 1
    controllers: int
    rate: Rate


@frozen
class Average:
    """Table 4/5's average: the mean over runs of each run's rate and time (runs without a figure left out)."""

    success_rate: float | None
    time_taken_s: float | None


Robustness = Mapping[str, Mapping[str, Rate]]  # Tables 6-8: family -> environment -> its episodes


@frozen
class Reading:
    """Every table under one reading of the tested set (front, paper, population)."""

    controllers: int
    controllers_per_run: tuple[int, ...]
    trials: tuple[RunRate, ...]  # Tables 4/5, one row a run
    average: Average
    episodes: int
    diverged: int
    robustness: Robustness  # Tables 6-8, each environment's episodes pooled over runs
    robustness_by_run: tuple[Robustness, ...]


@frozen
class Tests:
    """The headline Tables 4/5 (the `evaluation.test_controllers` reading)."""

    trials: tuple[RunRate, ...]
    average: Average
    episodes: int | None = None  # None in summaries of the earliest format
    diverged: int | None = None


@frozen
class Checks:
    """What the validity checks read: how much was tested, what diverged, how deep a robot went into a wall."""

    test_episodes: int
    diverged_test_episodes: int
    max_penetration_m: float
    penetration_sampled_every_steps: int


@frozen
class TestResults:
    """The tests' tables: every reading, the headline ones (`tests`, `robustness`: Tables 4-8), the checks, and with
    a sweep the robustness of each variant."""

    readings: Mapping[str, Reading]
    tests: Tests
    robustness: Robustness
    checks: Checks | None
    robustness_by_variant: tuple[Robustness, ...] | None = None


@frozen
class FrontMember:
    """A controller on a Pareto front: its evolution fitness (None: diverged), hidden units, where it is."""

    fitness: float | None
    hidden: int
    member: int  # its slot in its run's final population, from 0
    run: int | None = None  # from 1, on the global front only


@frozen
class RunEvolution:
    seed: int
    front: tuple[FrontMember, ...]  # the final first front, fewest hidden units first
    hypervolume: tuple[float, ...]  # one a generation


@frozen
class EvolutionSummary:
    """Tables 2/3: each run's final front and hypervolume by generation, and the global front over all runs."""

    runs: tuple[RunEvolution, ...]
    global_front: tuple[FrontMember, ...]


@frozen
class Protocol:
    """Which seeds made the figures: "held-out" (every run's seed chose nothing) or "selection"."""

    seeds: str
    selection_seeds: tuple[int, int]
    run_seeds: tuple[int, ...]


@frozen
class Timing:
    compile_s: float
    generation_s: float
    evolution_s: float
    tests_s: float
    total_s: float  # compile, evolution and tests: every sitting of a resumed run (its tests run in the last)
    device: str
    sittings: int = 1  # how many sittings the evolution took (1 + its resumes); the seconds add them up
    compiles: Mapping[str, Any] = dataclasses.field(default_factory=dict)  # the compilation cache's state


@frozen
class Provenance:
    versions: Mapping[str, str]
    git_commit: str | None
    model_code: str | None = None  # provenance.model_code; None in summaries written before it was recorded
    xla_flags: str | None = None  # provenance.xla_flags; None in summaries written before it was recorded


@frozen
class Validity:
    valid: bool
    reasons: tuple[str, ...]
    penetration_bound_m: float | None = None  # None in summaries written before the bound was recorded


@frozen
class Spread:
    """A figure over repeats: mean, standard deviation, range (all None without a value) and how many."""

    mean: float | None
    sd: float | None
    min: float | None
    max: float | None
    n: int


@frozen
class SweepRow:
    """One sweep variant: its overrides, its runs (indices into the run lists), their test and front figures."""

    overrides: Mapping[str, Any]
    runs: tuple[int, ...]
    success_rate: Spread
    time_taken_s: Spread
    fittest_hidden: Spread
    fittest_fitness: Spread
    global_front_hidden: tuple[int, ...]


@frozen
class Summary:
    """A finished run: its config (as config.json holds it), seeds, evolution, tests, checks and how it ran."""

    behaviour: str
    config: ExperimentConfig  # summary.json holds it as config.json does
    protocol: Protocol | None
    evolution: EvolutionSummary
    results: TestResults
    diverged_in_evolution: int  # member evaluations whose world diverged
    timing: Timing
    provenance: Provenance | None
    validity: Validity | None
    sweep: tuple[SweepRow, ...] | None = None

    @property
    def tests(self) -> Tests:
        return self.results.tests

    @property
    def readings(self) -> Mapping[str, Reading]:
        return self.results.readings

    @property
    def robustness(self) -> Robustness:
        return self.results.robustness

    @property
    def checks(self) -> Checks | None:
        return self.results.checks

    @property
    def reading(self) -> str:
        """The reading of the headline tests (`evaluation.test_controllers`)."""
        return self.config.evaluation.test_controllers

    @property
    def robustness_reading(self) -> str:
        """The reading of the headline robustness tables (`evaluation.robustness_controllers`)."""
        return self.config.evaluation.robustness_controllers


@frozen
class ControllerRow:
    """One final member (a row of controllers.csv): who it is, which readings hold it, its episodes and successes
    in each test family (the moving source's as Table 8 counts them: an episode per spot)."""

    run: int  # from 1
    member: int
    hidden: int
    fitness: float | None  # None: diverged
    readings: Mapping[str, bool]  # reading -> whether it holds this member
    episodes: Mapping[str, int]  # family -> episodes
    successes: Mapping[str, int]  # family -> successes


@frozen
class GenerationRow:
    """One repeat's line of the generation log (generations.csv)."""

    generation: int  # from 1
    run: int  # from 1
    best_fitness: float | None  # None: every member diverged
    front_size: int
    hypervolume: float | None
    diverged: int  # members whose world diverged
    best_by_hidden: tuple[float | None, ...]  # the best fitness with h hidden units, h = 0 .. num_hidden
    evaluations: int | None = None  # controllers evaluated this generation (None: a log of an earlier version)
    vacant: int = 0  # slots of the evaluated population without a member (PDE's acceptance)


class PathPanel(NamedTuple):
    """Recorded paths in one world: (controllers, T, 3) poses, one every output.record_every control steps."""

    name: str  # the world's row: "evolution", a start ("TL"), an obstacle shift ("X+0.05"), "moving"
    world: World
    paths: np.ndarray


class PathLabels(NamedTuple):
    """Each figure's legend: which run each path's controller comes from, and its hidden units."""

    tests: list[str]
    robustness: list[str]
    moving_source: list[str]


class PlottedPaths(NamedTuple):
    """The paths report.md draws, each with the world it ran in: the headline reading's fittest in the evolution
    environment (`tests`) and under the moving source, the robustness reading's fittest in every other start and
    obstacle shift."""

    tests: PathPanel
    start_positions: tuple[PathPanel, ...]
    obstacles: tuple[PathPanel, ...]
    moving_source: PathPanel | None
    labels: PathLabels

    def fittest(self, count: int) -> PlottedPaths:
        """The same figures with the `count` fittest paths where several are drawn (the evolution environment, the
        moving source), as a run draws `evaluation.num_trajectories` of them."""
        tests = self.tests._replace(paths=self.tests.paths[:count])
        moving = None if self.moving_source is None else self.moving_source._replace(
            paths=self.moving_source.paths[:count])  # fmt: skip
        labels = self.labels._replace(tests=self.labels.tests[:count], moving_source=self.labels.moving_source[:count])
        return self._replace(tests=tests, moving_source=moving, labels=labels)
