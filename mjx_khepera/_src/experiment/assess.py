"""The paper's tests of the evolved controllers (Sections VII and VIII), under every reading of "the controllers".

Every member of every run's final population is tested, so each reading (`evaluation.test_controllers`: the
Pareto "front", the "paper"'s step-3.2 set, the whole "population") is a mask over the same episodes:
- testing (Tables 4, 5): the evolution environment, `test_trials` times each;
- start positions (Table 6): TL, TR, BL, BR, CO, `robustness_trials` times each;
- obstacles (Table 7): the two obstacles in place and shifted X+-0.05 / Z+-0.05 (Webots axes: X is our y, "up";
  Z is our -x, "left", so Z+0.05 moves the obstacles left);
- moving source (Table 8): the source at TL, TR, BR, BL, CO for 60 s each, one 300 s episode.
The first three share the evolution's episode length and run as ONE batched program over a world axis; the
moving source, five times longer, is the second. Success and time taken are defined in
`experiment.EvaluationConfig`. A diverged episode is a failure and is counted apart in every table. Each
controller runs under its own run's settings (a sweep's variants differ).
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

import pde
from mjx_khepera._src.config import START_SAMPLINGS, EnvConfig, EvaluationConfig, moving_source_config, shift_names
from mjx_khepera._src.episode.rollout import broadcast_batch, device_mesh, make_evaluator, precompile_evaluator
from mjx_khepera._src.episode.step import EpisodeStats
from mjx_khepera._src.evolution.settings import RunPlan, RunSettings
from mjx_khepera._src.experiment.plotted_paths import plotted_paths
from mjx_khepera._src.reporting.results import (
    Average,
    Checks,
    ControllerRow,
    PlottedPaths,
    Rate,
    Reading,
    Robustness,
    RunRate,
    TestResults,
    Tests,
)
from mjx_khepera._src.sim.arena import World, deepest_penetration, make_world, path_clearance, stack_worlds

PAD_TO = 8  # controllers are padded to a multiple of this, so few distinct shapes are ever compiled
FAMILIES = ("start_positions", "obstacles", "moving_source")


class Controllers(NamedTuple):
    """The controllers under test, flattened over runs."""

    genomes: pde.MaskedNetwork  # leading axis K
    run: np.ndarray  # (K,) repeat index
    member: np.ndarray  # (K,) slot in that repeat's population
    fitness: np.ndarray  # (K,) evolution fitness (last generation)
    hidden: np.ndarray  # (K,) hidden units used


class TrialWorld(NamedTuple):
    """One world the final controllers are tested in (Sections VII-VIII), a table row."""

    family: str  # "tests" | "start_positions" | "obstacles" | "moving_source"
    name: str  # e.g. "TL", "X+0.05"
    world: World
    trials: int  # episodes per controller


class Program(NamedTuple):
    """One of the tests' compiled programs: its worlds, run under `env` (whose episode length they share)."""

    env: EnvConfig
    worlds: tuple[TrialWorld, ...]


class TestPlan(NamedTuple):
    """What the tests run and how they are read, derived once from the run's plan."""

    static: Program  # Tables 4-7, the evolution's episode length
    moving: Program | None  # Table 8's 300 s episodes; None where the moving source is not tested
    evaluation: EvaluationConfig
    record_every: int  # control steps between recorded poses
    devices: int
    runs: int  # repeats, every variant's
    variants: int  # a sweep's variants (0 without a sweep)
    repeats: int  # repeats a variant


class Trials(NamedTuple):
    """One program's episodes: stats and recorded paths (K, N, ...), each of the N episode columns' world index."""

    worlds: tuple[TrialWorld, ...]
    stats: EpisodeStats
    paths: np.ndarray
    world_index: np.ndarray


def test_plan(plan: RunPlan) -> TestPlan:
    cfg = plan.cfg
    moving = None
    if "moving_source" in cfg.evaluation.robustness:
        moving = Program(moving_source_config(cfg).env, _moving_environments(cfg))
    static = Program(cfg.env, static_environments(cfg))
    o = cfg.optimiser
    return TestPlan(static, moving, cfg.evaluation, cfg.output.record_every, cfg.devices, len(plan.seeds),
                    len(cfg.sweep), o.repeats)  # fmt: skip


def reading_masks(objectives: np.ndarray) -> dict[str, np.ndarray]:
    """(runs, pop) masks of each reading over the final population's objectives (runs, pop, 2) = (-fitness,
    hidden); a diverged (non-finite) member is in none."""
    return {name: np.asarray(mask) for name, mask in _reading_masks(jnp.asarray(objectives)).items()}


@jax.jit  # one program (eager, each of its operations would be one)
def _reading_masks(obj: jax.Array) -> dict[str, jax.Array]:
    finite = jnp.all(jnp.isfinite(obj), axis=-1)
    front = jax.vmap(pde.nondominated_mask)(obj) & jax.vmap(pde.first_occurrence_mask)(obj)
    best = jnp.min(jnp.where(finite[..., None], obj, jnp.inf), axis=1, keepdims=True)
    optimal_in_one = jnp.any(obj == best, axis=-1)  # Section III, step 3.2's definition; ties all count
    masks = {"front": front, "paper": optimal_in_one, "population": jnp.ones_like(finite)}
    return {name: mask & finite for name, mask in masks.items()}


def pick(population: pde.MaskedNetwork, objectives: np.ndarray, mask: np.ndarray) -> Controllers:
    """The members of mask (runs, pop), flattened in run order (host arrays); a member without objectives (a
    vacant slot of PDE's acceptance, or a diverged member) has hidden units -1."""
    run, member = np.nonzero(np.asarray(mask))
    genomes = jax.tree.map(lambda x: np.asarray(x)[run, member], population)
    obj = np.asarray(objectives)[run, member]
    hidden = np.where(np.isfinite(obj[:, 1]), obj[:, 1], -1).astype(int)
    return Controllers(genomes, run, member, -obj[:, 0], hidden)


def pareto_controllers(population: pde.MaskedNetwork, objectives: np.ndarray) -> Controllers:
    """Each run's final first front (duplicates of one objective vector once), flattened.
    population leaves: (runs, pop, ...); objectives: (runs, pop, 2) = (-fitness, hidden)."""
    return select_controllers("front", population, objectives)


def select_controllers(which: str, population: pde.MaskedNetwork, objectives: np.ndarray) -> Controllers:
    """One reading's controllers: "front", "paper" or "population" (`evaluation.test_controllers`)."""
    return pick(population, objectives, reading_masks(objectives)[which])


def static_environments(cfg) -> tuple[TrialWorld, ...]:
    """The evolution environment (Tables 4, 5: "the same environmental setting as that used during evolution"),
    then the robustness variants that share the evolution's episode length (Tables 6, 7)."""
    ev, env = cfg.evaluation, cfg.env
    envs = [TrialWorld("tests", "evolution", make_world(env, obstacles=False), ev.test_trials)]
    if "start_positions" in ev.robustness:
        envs += [
            TrialWorld("start_positions", s, make_world(env, start=s, obstacles=False), ev.robustness_trials)
            for s in ev.start_positions
        ]
    if "obstacles" in ev.robustness and env.arena.obstacles:
        envs += [
            TrialWorld("obstacles", name, make_world(env, obstacle_shift=shift), ev.robustness_trials)
            for name, shift in shift_names(ev.obstacle_shift_m).items()
        ]
    return tuple(envs)


def run_trials(key, model, controllers: Controllers, program: Program, settings: RunSettings, tests: TestPlan):
    """Every controller in every world of the program, `trials` episodes each, under its own run's settings: one
    jitted call. Where a run draws its random starts once ("run" start sampling), a controller's "tests" episodes
    start from that run's starts in turn."""
    genomes, worlds, params, world_index = trial_batch(controllers, program.worlds, settings)
    evaluator = make_evaluator(program.env, tests.record_every, device_mesh(tests.devices))
    stats, paths = evaluator(key, model, genomes, worlds, params)
    cut = lambda tree: jax.tree.map(lambda x: np.asarray(x)[: controllers.run.shape[0]], tree)  # noqa: E731
    return Trials(program.worlds, cut(stats), cut(paths), world_index)


def tests_key(plan: RunPlan) -> jax.Array:
    """The key of a run's tests (`assess`), from the plan's tests seed."""
    return jax.random.key(plan.tests_seed)


def static_trials(key, model, controllers: Controllers, settings: RunSettings, tests: TestPlan) -> Trials:
    """Tables 4-7: `run_trials` in the static program with the first half of the tests' key (the moving source
    takes the second)."""
    return run_trials(jax.random.split(key)[0], model, controllers, tests.static, settings, tests)


def trial_batch(controllers: Controllers, envs: tuple[TrialWorld, ...], settings: RunSettings):
    """run_trials' batch: genomes and worlds (K', N) with K padded to a multiple of PAD_TO, each row's params,
    and each episode column's environment index (host arrays: the evaluator's one program takes them)."""
    world_index = np.repeat(np.arange(len(envs)), [e.trials for e in envs])
    trial = np.concatenate([np.arange(e.trials) for e in envs])
    shared = jax.tree.map(lambda x: np.asarray(x)[world_index], stack_worlds([e.world for e in envs]))
    k = controllers.run.shape[0]
    padded = -(-k // PAD_TO) * PAD_TO
    pad = lambda x: np.concatenate([np.asarray(x), np.repeat(np.asarray(x)[:1], padded - k, axis=0)])  # noqa: E731
    genomes = jax.tree.map(pad, controllers.genomes)
    run = np.concatenate([controllers.run, np.repeat(controllers.run[:1], padded - k)])
    g, w = broadcast_batch(genomes, shared, 1, 1)
    tests = np.array([envs[i].family == "tests" for i in world_index])
    w = _own_starts(w, run, tests, trial, settings)
    return g, w, jax.tree.map(lambda x: np.asarray(x)[run], settings.model), world_index


def precompile(model, population: pde.MaskedNetwork, settings: RunSettings, tests: TestPlan) -> None:
    """Compile `assess`'s programs for a population of this shape (leaves (runs, pop, ...)), e.g. the initial one
    in a thread while the evolution runs: the tests then start at once."""
    shape = population.hidden_mask.shape[:2]
    everyone = pick(population, np.zeros(shape + (2,), np.float32), np.ones(shape, bool))
    mesh, key = device_mesh(tests.devices), jax.random.key(0)
    for program in (tests.static, tests.moving):
        if program is not None:
            genomes, worlds, params, _ = trial_batch(everyone, program.worlds, settings)
            precompile_evaluator(program.env, tests.record_every, mesh, key, model, genomes, worlds, params)


def _own_starts(worlds: World, run, tests: np.ndarray, trial: np.ndarray, settings: RunSettings) -> World:
    """Worlds (K, N) with each "tests" column of a "run"-sampling controller starting from its run's starts."""
    run_starts, sampling = np.asarray(settings.run_starts), np.asarray(settings.sampling)
    starts = run_starts[run][:, trial % run_starts.shape[1]]  # (K, N, 3)
    own = (sampling[run] == START_SAMPLINGS.index("run"))[:, None] & tests[None, :] & worlds.random_start
    return worlds._replace(
        start_pose=np.where(own[..., None], starts, worlds.start_pose), random_start=worlds.random_start & ~own
    )


def max_penetration(trials: Trials, env: EnvConfig) -> float:
    """m: the deepest the robot's body went into a wall or obstacle in the trials' recorded paths (0 where it never
    touched). Sampled every output.record_every control steps."""
    obstacles = np.asarray(stack_worlds([e.world for e in trials.worlds]).obstacle_xy)[trials.world_index]  # (N, n, 2)
    gaps = path_clearance(np.asarray(trials.paths)[..., :2], obstacles, env.arena)
    return deepest_penetration(gaps, env.robot.body_radius)


def rate_of(stats, mask: np.ndarray, stay_s: float, segment: int = 0) -> Rate:
    """Success rate (%), time taken (s, over successes) and the stricter "stayed" rate (at least stay_s s inside
    the success radius) of the episodes selected by mask (K, N)."""
    reached = np.isfinite(stats.first_reach_s[..., segment]) & ~stats.diverged & mask
    stayed = (stats.time_in_source_s >= stay_s) & ~stats.diverged & mask
    times = stats.first_reach_s[..., segment][reached]
    n = int(mask.sum())
    rate = lambda hits: 100.0 * float(hits.sum()) / n if n else None  # noqa: E731  (no episode: no rate, never 0 %)
    return Rate(
        success_rate=rate(reached),
        time_taken_s=float(times.mean()) if times.size else None,
        episodes=n,
        successes=int(reached.sum()),
        diverged=int((stats.diverged & mask).sum()),
        stayed_rate=rate(stayed),
    )


class Assessment(NamedTuple):
    """The tests' results: summary.json's tables (`TestResults`), the plotted paths with their worlds
    (`PlottedPaths`), and each tested controller's row (controllers.csv)."""

    results: TestResults
    paths: PlottedPaths
    controllers: list[ControllerRow]


def assess(
    key: jax.Array, model, population: pde.MaskedNetwork, objectives: np.ndarray, settings: RunSettings, plan: RunPlan
) -> Assessment:
    """All the paper's tests of every final member (population leaves (runs, pop, ...), objectives (runs, pop,
    2)), reported under each reading; `evaluation.test_controllers` / `robustness_controllers` name the reading
    of the headline `tests` and `robustness` sections and of the plotted paths."""
    tests = test_plan(plan)
    masks = reading_masks(objectives)
    # Every member, diverged ones too (in no reading): the batch's shape is then known before evolution ends.
    everyone = pick(population, objectives, np.ones(masks["population"].shape, bool))
    member_of = {name: mask[everyone.run, everyone.member] for name, mask in masks.items()}
    static = static_trials(key, model, everyone, settings, tests)
    depths = [max_penetration(static, tests.static.env)]
    moving = None
    if tests.moving is not None and everyone.run.size:
        moving = run_trials(jax.random.split(key)[1], model, everyone, tests.moving, settings, tests)
        depths.append(max_penetration(moving, tests.moving.env))
    readings = {name: _reading(static, moving, everyone.run, mine, tests) for name, mine in member_of.items()}
    ev = tests.evaluation
    default, robust = readings[ev.test_controllers], readings[ev.robustness_controllers]
    checks = Checks(default.episodes, default.diverged, max(depths), tests.record_every)
    by_variant = None
    if tests.variants:
        robust_members = member_of[ev.robustness_controllers]
        by_variant = tuple(
            _robustness(static, moving, robust_members & (everyone.run // tests.repeats == v), ev)
            for v in range(tests.variants)
        )
    headline = Tests(default.trials, default.average, default.episodes, default.diverged)
    results = TestResults(readings, headline, robust.robustness, checks, by_variant)
    shown = fittest_first(everyone, np.flatnonzero(member_of[ev.test_controllers]))
    robust_shown = fittest_first(everyone, np.flatnonzero(member_of[ev.robustness_controllers]))
    plotted = plotted_paths(static, moving, everyone, shown, robust_shown, ev.num_trajectories)
    return Assessment(results, plotted, _controller_rows(static, moving, everyone, member_of))


def _reading(static: Trials, moving: Trials | None, run, mine: np.ndarray, tests: TestPlan) -> Reading:
    """One reading's tables: Table 4/5's rows per run and their average, and Tables 6-8 pooled and per run."""
    ev = tests.evaluation
    in_tests = np.array([static.worlds[i].family == "tests" for i in static.world_index])
    rows = []
    for r in range(tests.runs):
        ours = mine & (run == r)
        rows.append(RunRate(r + 1, int(ours.sum()), rate_of(static.stats, ours[:, None] & in_tests, ev.stay_s)))
    every = rate_of(static.stats, mine[:, None] & in_tests, ev.stay_s)
    return Reading(
        controllers=int(mine.sum()),
        controllers_per_run=tuple(row.controllers for row in rows),
        trials=tuple(rows),
        average=_average(rows),
        episodes=every.episodes,
        diverged=every.diverged,
        robustness=_robustness(static, moving, mine, ev),
        robustness_by_run=tuple(_robustness(static, moving, mine & (run == r), ev) for r in range(tests.runs)),
    )


def _robustness(static: Trials, moving: Trials | None, mine: np.ndarray, ev: EvaluationConfig) -> Robustness:
    """Tables 6-8 over the controllers of mine (K,): {family: {environment: its Rate}}."""
    table = {}
    for i, e in enumerate(static.worlds):
        if e.family != "tests":
            columns = mine[:, None] & (static.world_index == i)
            table.setdefault(e.family, {})[e.name] = rate_of(static.stats, columns, ev.stay_s)
    if moving is not None:
        table["moving_source"] = _moving_table(moving.stats, mine, ev)
    return table


def _moving_environments(cfg) -> tuple[TrialWorld, ...]:
    """Table 8's one world: the source on its schedule, robustness_trials episodes each."""
    world = make_world(moving_source_config(cfg).env, obstacles=False)
    return (TrialWorld("moving_source", "moving", world, cfg.evaluation.robustness_trials),)


def _moving_table(stats, mine: np.ndarray, ev: EvaluationConfig) -> dict[str, Rate]:
    """Each spot of the source's schedule: the first reach within its period. The time inside is counted over the
    whole episode, not per period: no stayed rate."""
    mask = np.broadcast_to(mine[:, None], stats.diverged.shape)
    period = ev.moving_source_period_s
    return {
        name: dataclasses.replace(
            rate_of(stats, mask, ev.stay_s, segment=s), stayed_rate=None, period_s=(s * period, (s + 1) * period)
        )  # fmt: skip
        for s, name in enumerate(ev.moving_source)
    }


def fittest_first(controllers: Controllers, which: np.ndarray) -> np.ndarray:
    """The indices `which`, highest evolution fitness first (ties: fewer hidden units first; diverged last)."""
    fitness = np.nan_to_num(controllers.fitness[which], nan=-np.inf)
    return which[np.lexsort((controllers.hidden[which], -fitness))]


def _controller_rows(static: Trials, moving: Trials | None, everyone: Controllers, member_of: dict) -> list:
    """One row per final member (controllers.csv): who it is, which readings hold it, and its episodes and
    successes in each family (runs counted from 1, as in report.md); the moving source's, as Table 8 counts
    them, one episode per spot of each 300 s run."""
    reached = np.isfinite(static.stats.first_reach_s[..., 0]) & ~static.stats.diverged
    families = [e.family for e in static.worlds]
    columns = {family: np.array([families[j] == family for j in static.world_index]) for family in families}
    rows = []
    for i in range(everyone.run.size):
        episodes = {family: int(c.sum()) for family, c in columns.items()}
        successes = {family: int(reached[i, c].sum()) for family, c in columns.items()}
        if moving is not None:
            found = np.isfinite(moving.stats.first_reach_s[i]) & ~moving.stats.diverged[i][:, None]  # (trials, spots)
            episodes["moving_source"], successes["moving_source"] = int(found.size), int(found.sum())
        fitness = float(everyone.fitness[i]) if np.isfinite(everyone.fitness[i]) else None  # None: diverged
        readings = {name: bool(mask[i]) for name, mask in member_of.items()}
        rows.append(ControllerRow(int(everyone.run[i]) + 1, int(everyone.member[i]), int(everyone.hidden[i]),
                                  fitness, readings, episodes, successes))  # fmt: skip
    return rows


def _average(rows: list[RunRate]) -> Average:
    """Mean over runs of success rate and time taken (runs without any success have no time)."""
    times = [r.rate.time_taken_s for r in rows if r.rate.time_taken_s is not None and r.rate.episodes]
    rates = [r.rate.success_rate for r in rows if r.rate.episodes]
    return Average(float(np.mean(rates)) if rates else None, float(np.mean(times)) if times else None)
