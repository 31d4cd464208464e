"""How long a campaign's steps take, from the work each asks for and the rates already measured.

The unit of work is the robot-step: one physics step (`sim.timestep`) of one robot, sensing and control included.
A run's evolution asks for repeats x population x episodes per evaluation x generations episodes, its tests for
every final member's test, start-pose, obstacle and moving-source episodes; a benchmark or landscape step for its
batches. Time = a fixed cost per command (start, compiling, reports) + robot-steps / the device's rate at that
batch (log-log interpolation between measured batches). An estimate, not a promise: it says which step would not
fit a machine's lease.
"""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path

from mjx_khepera._src.campaign.plan import TABLES, Campaign, Step
from mjx_khepera._src.config import ExperimentConfig


@dataclasses.dataclass(frozen=True)
class Profile:
    """A device's measured rates: (batch, robot-steps/s) rows, and the fixed cost of one run command."""

    name: str
    rates: tuple[tuple[int, float], ...]
    cold_run_s: float  # a run's start, compiles and reports with an empty compilation cache
    cached_run_s: float  # the same with its programs in the cache

    def rate(self, batch: int) -> float:
        rows = self.rates
        if batch <= rows[0][0]:
            return rows[0][1] * batch / rows[0][0]  # below the smallest measured batch the step time is flat
        for (b0, r0), (b1, r1) in zip(rows, rows[1:]):
            if batch <= b1:
                t = math.log(batch / b0) / math.log(b1 / b0)
                return math.exp(math.log(r0) + t * math.log(r1 / r0))
        return rows[-1][1]


# One NVIDIA H100 (README "Speed": the MJX rollout at 8.6 M robot-steps/s at batch 300 and 230 M at 100 000); the
# batches between from the kinematic step on one H200 of 2026-12-17 (62.4 M at 3 000, 217 M at 30 000), the two
# cards within 15 % of each other where both were measured. A run's fixed cost from the H200's phototaxis
# experiment (total 50.2 s cold, 7.9 s of it evolution; 21.0 s cached) plus about 6 s to start the process.
H100 = Profile("one NVIDIA H100", ((300, 8.6e6), (3_000, 62.4e6), (30_000, 217e6), (100_000, 230e6)), 48.0, 19.0)
# The 2-core development CPU (XLA:CPU): 0.31 M robot-steps/s in a 6-repeat phototaxis evolution (900 episodes
# of 1 875 steps a generation in 5.5 s), 0.28 M in the paper's phototaxis run (281 M in 1 009 s); the smoke run's
# 88 s cold and 24 s cached as the fixed cost. Other CPUs: scaled by their cores (an optimistic guess).
CPU_2_CORES = Profile("the 2-core development CPU", ((1, 0.3e6), (1_000_000, 0.3e6)), 85.0, 25.0)
TABLE_S = 15.0  # a table command: start, read the runs, write Markdown and plots


def profile_for(platform: str, cores: int | None = None) -> Profile:
    """The profile of this machine's JAX platform ("cpu", "gpu", ...)."""
    if platform != "cpu":
        return H100
    scale = (cores or os.cpu_count() or 2) / 2
    rates = tuple((b, r * scale) for b, r in CPU_2_CORES.rates)
    return dataclasses.replace(
        CPU_2_CORES, name=f"this CPU ({cores or os.cpu_count()} cores, 2-core rates scaled)", rates=rates
    )


def run_work(cfg: ExperimentConfig) -> list[tuple[int, int]]:
    """(batch, robot-steps) of a run's two phases: the evolution and the tests. A generation whose step scores
    candidates itself (PDE's acceptance "dominates") is counted at its bound: step 3.1 and every refill round, each
    an evaluation of the whole batch (the batch's rounds run until its last run's slots are filled)."""
    from mjx_khepera._src.evolution.algorithms import algorithm_of  # noqa: PLC0415 (JAX, only when asked)
    from mjx_khepera._src.evolution.settings import run_plan  # noqa: PLC0415

    opt, ev, sim, plan = cfg.optimiser, cfg.evaluation, cfg.env.sim, run_plan(cfg)
    steps = round(sim.episode_s / sim.timestep)
    episodes = len(plan.seeds) * opt.population * plan.episodes
    rounds = max((getattr(p, "max_rounds", 0) for v, p in zip(plan.runs, plan.algorithm_params)
                  if algorithm_of(v).algorithm.evaluates(p)), default=0)  # fmt: skip
    members = len(plan.seeds) * opt.population
    static = ev.test_trials
    if "start_positions" in ev.robustness:
        static += ev.robustness_trials * len(ev.start_positions)
    if "obstacles" in ev.robustness and cfg.env.arena.obstacles:
        static += ev.robustness_trials * 5  # in place and moved X+-, Z+-
    moving = ev.robustness_trials * len(ev.moving_source) if "moving_source" in ev.robustness else 0
    moving_steps = round(ev.moving_source_period_s * len(ev.moving_source) / sim.timestep)
    tests = [(members * static, members * static * steps), (members * moving, members * moving * moving_steps)]
    return [(episodes, episodes * steps * opt.generations * (1 + rounds)), *[w for w in tests if w[0]]]


def step_seconds(step: Step, profile: Profile, cold: bool) -> float:
    """The estimated wall time of one step on a device of this profile."""
    if step.kind in TABLES:
        return TABLE_S
    if step.kind == "run":
        return _runs_seconds([_load(step.target[0], step.sets)], profile, cold)
    if step.kind == "landscape":
        return _landscape_seconds(step, profile, cold)
    if step.kind == "levers":  # no variant starts after its budget; the last one started runs on
        return float(_flag(step.args, "--budget-s", "190")) + 60.0
    if step.kind == "paper":
        folder = Path(step.target[0])
        configs = [_load(folder / f"{b}.yaml", step.sets) for b in ("phototaxis", "rf_localization")]
        return _runs_seconds(configs, profile, cold)
    return _bench_seconds(step, profile)


def _runs_seconds(configs: list[ExperimentConfig], profile: Profile, cold: bool) -> float:
    fixed = profile.cold_run_s if cold else profile.cached_run_s
    return sum(fixed + sum(w / profile.rate(b) for b, w in run_work(cfg)) for cfg in configs)


def _landscape_seconds(step: Step, profile: Profile, cold: bool) -> float:
    from mjx_khepera._src.experiment.landscape import panel_size  # noqa: PLC0415

    cfg = _load(step.target[0], step.sets)
    batch = panel_size(cfg, step.args)
    steps = round(cfg.env.sim.episode_s / cfg.env.sim.timestep)
    fixed = profile.cold_run_s / 2 if cold else profile.cached_run_s / 2
    return fixed + batch * steps / profile.rate(batch)


def _bench_seconds(step: Step, profile: Profile) -> float:
    """The MJX rows (compile and reps + 1 calls of a 60 s episode per batch) and a fixed minute for the rest; the
    CPU rows are bounded by --cpu-max-steps."""
    steps = round(60.0 / 0.032)
    mjx = sum(20.0 + 4 * b * steps / profile.rate(b) for b in map(int, step.target))
    cpu_batches = _flag(step.args, "--cpu-batches", "300,3000,30000")
    cpu_cap = float(_flag(step.args, "--cpu-max-steps", "3e7"))
    cpu = (
        0.0
        if "--skip-cpu" in step.args
        else sum(
            min(int(b) * steps, cpu_cap) / CPU_2_CORES.rate(int(b)) * 2 / (os.cpu_count() or 2)
            for b in cpu_batches.split(",")
        )
    )
    return 60.0 + mjx + cpu


def _flag(args: tuple[str, ...], flag: str, default: str) -> str:
    return args[args.index(flag) + 1] if flag in args[:-1] else default


def _load(path: str | Path, sets: tuple[str, ...]) -> ExperimentConfig:
    from mjx_khepera._src.experiment.load import load_experiment  # noqa: PLC0415

    return load_experiment(path, list(sets))


def campaign_seconds(campaign: Campaign, profile: Profile, steps: list[Step] | None = None) -> list[float]:
    """Each step's estimate, in order; a step is cold where it asks for an empty cache or is the first to compile
    its programs (a later step of the same shapes finds them in the campaign's cache)."""
    seen: set[tuple] = set()
    out = []
    for step in steps if steps is not None else campaign.steps:
        shape = _shape(step)
        out.append(step_seconds(step, profile, cold=step.cache == "cold" or shape not in seen))
        seen.add(shape)
    return out


def _shape(step: Step) -> tuple:
    """What decides a step's compiled programs: for a run its task, algorithm and batch; else its definition."""
    if step.kind != "run":
        return (step.kind, *step.target, *step.sets)
    from mjx_khepera._src.evolution.settings import run_plan  # noqa: PLC0415

    cfg = _load(step.target[0], step.sets)
    opt, plan = cfg.optimiser, run_plan(cfg)
    return ("run", cfg.behaviour, opt.algorithm, len(plan.seeds), opt.population, plan.episodes, cfg.env.sim)
