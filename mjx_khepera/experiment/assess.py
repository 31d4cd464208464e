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

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

import pde
from mjx_khepera.config import START_SAMPLINGS, ExperimentConfig, moving_source_config, shift_names
from mjx_khepera.config.experiment_config import TEST_SEED_OFFSET
from mjx_khepera.episode.rollout import broadcast_batch, device_mesh, make_evaluator, precompile_evaluator
from mjx_khepera.evolution.settings import RunSettings, run_seeds
from mjx_khepera.reporting.results import PathPanel, PlottedPaths, Sections
from mjx_khepera.sim.arena import World, deepest_penetration, make_world, path_clearance, stack_worlds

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


def reading_masks(objectives: np.ndarray) -> dict[str, np.ndarray]:
    """(runs, pop) masks of each reading over the final population's objectives (runs, pop, 2) = (-fitness,
    hidden); a diverged (non-finite) member is in none."""
    obj = jnp.asarray(objectives)
    finite = jnp.all(jnp.isfinite(obj), axis=-1)
    front = jax.vmap(pde.nondominated_mask)(obj) & jax.vmap(pde.first_occurrence_mask)(obj)
    best = jnp.min(jnp.where(finite[..., None], obj, jnp.inf), axis=1, keepdims=True)
    optimal_in_one = jnp.any(obj == best, axis=-1)  # Section III, step 3.2's definition; ties all count
    masks = {"front": front, "paper": optimal_in_one, "population": jnp.ones_like(finite)}
    return {name: np.asarray(mask & finite) for name, mask in masks.items()}


def pick(population: pde.MaskedNetwork, objectives: np.ndarray, mask: np.ndarray) -> Controllers:
    """The members of mask (runs, pop), flattened in run order."""
    run, member = np.nonzero(np.asarray(mask))
    genomes = jax.tree.map(lambda x: x[run, member], population)
    obj = np.asarray(objectives)[run, member]
    return Controllers(genomes, run, member, -obj[:, 0], obj[:, 1].astype(int))


def pareto_controllers(population: pde.MaskedNetwork, objectives: np.ndarray) -> Controllers:
    """Each run's final first front (duplicates of one objective vector once), flattened.
    population leaves: (runs, pop, ...); objectives: (runs, pop, 2) = (-fitness, hidden)."""
    return select_controllers("front", population, objectives)


def select_controllers(which: str, population: pde.MaskedNetwork, objectives: np.ndarray) -> Controllers:
    """One reading's controllers: "front", "paper" or "population" (`evaluation.test_controllers`)."""
    return pick(population, objectives, reading_masks(objectives)[which])


def static_environments(cfg: ExperimentConfig) -> list[TrialWorld]:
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
    return envs


def run_trials(key, model, controllers: Controllers, envs: list[TrialWorld], settings: RunSettings, cfg):
    """Every controller in every environment, `env.trials` episodes each, under its own run's settings: one
    jitted call. Where a run draws its random starts once ("run" start sampling), a controller's "tests" episodes
    start from that run's starts in turn. Returns the stats and paths, (K, N, ...), and each of the N episode
    columns' environment index."""
    genomes, worlds, params, world_index = trial_batch(controllers, envs, settings)
    evaluator = make_evaluator(cfg.env, cfg.output.record_every, device_mesh(cfg.devices))
    stats, paths = evaluator(key, model, genomes, worlds, params)
    cut = lambda tree: jax.tree.map(lambda x: np.asarray(x)[: controllers.run.shape[0]], tree)  # noqa: E731
    return cut(stats), cut(paths), world_index


def tests_key(cfg: ExperimentConfig) -> jax.Array:
    """The key of a run's tests (`assess`): seed + TEST_SEED_OFFSET, apart from every repeat's seed."""
    return jax.random.key(cfg.seed + TEST_SEED_OFFSET)


def static_trials(key, model, controllers: Controllers, settings: RunSettings, cfg):
    """Tables 4-7: `run_trials` in every `static_environments` world with the first half of the tests' key (the
    moving source takes the second). Returns the worlds, then run_trials' stats, paths and world index."""
    envs = static_environments(cfg)
    return envs, *run_trials(jax.random.split(key)[0], model, controllers, envs, settings, cfg)


def trial_batch(controllers: Controllers, envs: list[TrialWorld], settings: RunSettings):
    """run_trials' batch: genomes and worlds (K', N) with K padded to a multiple of PAD_TO, each row's params,
    and each episode column's environment index."""
    world_index = np.repeat(np.arange(len(envs)), [e.trials for e in envs])
    trial = np.concatenate([np.arange(e.trials) for e in envs])
    shared = jax.tree.map(lambda x: np.asarray(x)[world_index], stack_worlds([e.world for e in envs]))
    k = controllers.run.shape[0]
    padded = -(-k // PAD_TO) * PAD_TO
    pad = lambda x: jnp.concatenate([x, jnp.repeat(x[:1], padded - k, axis=0)])  # noqa: E731
    genomes = jax.tree.map(pad, controllers.genomes)
    run = jnp.asarray(np.concatenate([controllers.run, np.repeat(controllers.run[:1], padded - k)]))
    g, w = broadcast_batch(genomes, shared, 1, 1)
    tests = np.array([envs[i].family == "tests" for i in world_index])
    w = _own_starts(w, run, tests, trial, settings)
    return g, w, jax.tree.map(lambda x: x[run], settings.model), world_index


def precompile(model, population: pde.MaskedNetwork, settings: RunSettings, cfg: ExperimentConfig) -> None:
    """Compile `assess`'s programs for a population of this shape (leaves (runs, pop, ...)), e.g. the initial one
    in a thread while the evolution runs: the tests then start at once."""
    shape = population.hidden_mask.shape[:2]
    everyone = pick(population, np.zeros(shape + (2,), np.float32), np.ones(shape, bool))
    mesh, key = device_mesh(cfg.devices), jax.random.key(0)
    programs = [(cfg, static_environments(cfg))]
    if "moving_source" in cfg.evaluation.robustness:
        programs.append((moving_source_config(cfg), _moving_environments(cfg)))
    for program_cfg, envs in programs:
        genomes, worlds, params, _ = trial_batch(everyone, envs, settings)
        precompile_evaluator(program_cfg.env, cfg.output.record_every, mesh, key, model, genomes, worlds, params)


def _own_starts(worlds: World, run, tests: np.ndarray, trial: np.ndarray, settings: RunSettings) -> World:
    """Worlds (K, N) with each "tests" column of a "run"-sampling controller starting from its run's starts."""
    starts = settings.run_starts[run][:, trial % settings.run_starts.shape[1]]  # (K, N, 3)
    own = (settings.sampling[run] == START_SAMPLINGS.index("run"))[:, None] & tests[None, :] & worlds.random_start
    return worlds._replace(
        start_pose=jnp.where(own[..., None], starts, worlds.start_pose), random_start=worlds.random_start & ~own
    )


def max_penetration(paths: np.ndarray, envs: list[TrialWorld], world_index: np.ndarray, cfg) -> float:
    """m: the deepest the robot's body went into a wall or obstacle in recorded paths (K, N, T, 3) whose columns
    ran in envs[world_index] (0 where it never touched). Sampled every output.record_every control steps."""
    obstacles = np.asarray(stack_worlds([e.world for e in envs]).obstacle_xy)[world_index]  # (N, n, 2)
    gaps = path_clearance(np.asarray(paths)[..., :2], obstacles, cfg.env.arena)
    return deepest_penetration(gaps, cfg.env.robot.body_radius)


def summarise(stats, mask: np.ndarray, stay_s: float, segment: int = 0) -> dict:
    """Success rate (%), time taken (s, over successes) and the stricter "stayed" rate (at least stay_s s inside
    the success radius) of the episodes selected by mask (K, N)."""
    reached = np.isfinite(stats.first_reach_s[..., segment]) & ~stats.diverged & mask
    stayed = (stats.time_in_source_s >= stay_s) & ~stats.diverged & mask
    times = stats.first_reach_s[..., segment][reached]
    n = int(mask.sum())
    rate = lambda hits: 100.0 * float(hits.sum()) / n if n else None  # noqa: E731  (no episode: no rate, never 0 %)
    return {
        "success_rate": rate(reached),
        "time_taken_s": float(times.mean()) if times.size else None,
        "episodes": n,
        "successes": int(reached.sum()),
        "diverged": int((stats.diverged & mask).sum()),
        "stayed_rate": rate(stayed),
    }


class Assessment(NamedTuple):
    """The tests' results: summary.json's tables (`Sections`), the plotted paths with their worlds
    (`PlottedPaths`), and each tested controller's row (controllers.csv)."""

    sections: Sections
    paths: PlottedPaths
    controllers: list[dict]

    @property
    def trajectories(self) -> dict:
        """The plotted paths as plain data (`PlottedPaths.as_dict`)."""
        return self.paths.as_dict()


def assess(
    key: jax.Array, model, population: pde.MaskedNetwork, objectives: np.ndarray, settings: RunSettings, cfg
) -> Assessment:
    """All the paper's tests of every final member (population leaves (runs, pop, ...), objectives (runs, pop,
    2)), reported under each reading; `evaluation.test_controllers` / `robustness_controllers` name the reading
    of the headline `tests` and `robustness` sections and of the plotted paths."""
    masks = reading_masks(objectives)
    # Every member, diverged ones too (in no reading): the batch's shape is then known before evolution ends.
    everyone = pick(population, objectives, np.ones(masks["population"].shape, bool))
    member_of = {name: mask[everyone.run, everyone.member] for name, mask in masks.items()}
    envs, stats, paths, world_index = static_trials(key, model, everyone, settings, cfg)
    depths = [max_penetration(paths, envs, world_index, cfg)]
    families = {family: [i for i, e in enumerate(envs) if e.family == family] for family in ("tests", *FAMILIES)}
    moving = None
    if "moving_source" in cfg.evaluation.robustness and everyone.run.size:
        moving = _moving_source(jax.random.split(key)[1], model, everyone, settings, cfg)
        depths.append(max_penetration(moving[1], moving[2], np.zeros(moving[1].shape[1], int), cfg))
    runs = len(run_seeds(cfg))
    readings = {
        name: _reading(stats, world_index, envs, moving, everyone.run, mine, runs, cfg)
        for name, mine in member_of.items()
    }
    ev = cfg.evaluation
    default, robust = readings[ev.test_controllers], readings[ev.robustness_controllers]
    tests = {k: default[k] for k in ("trials", "average", "episodes", "diverged")}
    checks = {
        "test_episodes": default["episodes"],
        "diverged_test_episodes": default["diverged"],
        "max_penetration_m": max(depths),
        "penetration_sampled_every_steps": cfg.output.record_every,
    }
    by_variant = [
        _robustness(stats, world_index, envs, moving, member_of[ev.robustness_controllers] & group, cfg)
        for group in _variant_masks(everyone, cfg)
    ]
    sections = Sections(readings, tests, robust["robustness"], checks, by_variant if cfg.sweep else None)
    shown = fittest_first(everyone, np.flatnonzero(member_of[ev.test_controllers]))
    robust_shown = fittest_first(everyone, np.flatnonzero(member_of[ev.robustness_controllers]))
    plotted = _plotted(paths, world_index, envs, families, moving, everyone, shown, robust_shown, cfg)
    rows = _controller_rows(stats, world_index, envs, moving, everyone, member_of)
    return Assessment(sections, plotted, rows)


def _reading(stats, world_index, envs, moving, run, mine: np.ndarray, runs: int, cfg) -> dict:
    """One reading's tables: Table 4/5's rows per run and their average, and Tables 6-8 pooled and per run."""
    stay = cfg.evaluation.stay_s
    tests = np.array([envs[i].family == "tests" for i in world_index])
    rows = []
    for r in range(runs):
        ours = mine & (run == r)
        rows.append({"run": r + 1, "controllers": int(ours.sum()), **summarise(stats, ours[:, None] & tests, stay)})
    every = summarise(stats, mine[:, None] & tests, stay)
    return {
        "controllers": int(mine.sum()),
        "controllers_per_run": [row["controllers"] for row in rows],
        "trials": rows,
        "average": _average(rows),
        "episodes": every["episodes"],
        "diverged": every["diverged"],
        "robustness": _robustness(stats, world_index, envs, moving, mine, cfg),
        "robustness_by_run": [
            _robustness(stats, world_index, envs, moving, mine & (run == r), cfg) for r in range(runs)
        ],
    }


def _robustness(stats, world_index, envs, moving, mine: np.ndarray, cfg) -> dict:
    """Tables 6-8 over the controllers of mine (K,): {family: {environment: summarise}}."""
    stay, table = cfg.evaluation.stay_s, {}
    for i, e in enumerate(envs):
        if e.family != "tests":
            table.setdefault(e.family, {})[e.name] = summarise(stats, mine[:, None] & (world_index == i), stay)
    if moving is not None:
        table["moving_source"] = _moving_table(moving[0], mine, cfg)
    return table


def _variant_masks(controllers: Controllers, cfg: ExperimentConfig) -> list[np.ndarray]:
    """(K,) masks of each sweep variant's own controllers."""
    variant = controllers.run // cfg.optimiser.repeats
    return [variant == v for v in range(len(cfg.sweep))]


def _moving_environments(cfg: ExperimentConfig) -> list[TrialWorld]:
    """Table 8's one world: the source on its schedule, robustness_trials episodes each."""
    world = make_world(moving_source_config(cfg).env, obstacles=False)
    return [TrialWorld("moving_source", "moving", world, cfg.evaluation.robustness_trials)]


def _moving_source(key, model, controllers: Controllers, settings, cfg: ExperimentConfig):
    """Table 8's 300 s episodes: stats (K, trials) with one first reach per period, the paths, the environment."""
    envs = _moving_environments(cfg)
    stats, paths, _ = run_trials(key, model, controllers, envs, settings, moving_source_config(cfg))
    return stats, paths, envs


def _moving_table(stats, mine: np.ndarray, cfg: ExperimentConfig) -> dict:
    ev, table = cfg.evaluation, {}
    mask = np.broadcast_to(mine[:, None], stats.diverged.shape)
    for s, name in enumerate(ev.moving_source):
        start, end = s * ev.moving_source_period_s, (s + 1) * ev.moving_source_period_s
        row = summarise(stats, mask, ev.stay_s, segment=s)
        row.pop("stayed_rate")  # time inside is counted over the whole 300 s, not per period
        table[name] = {**row, "period_s": [start, end]}
    return table


def fittest_first(controllers: Controllers, which: np.ndarray) -> np.ndarray:
    """The indices `which`, highest evolution fitness first (ties: fewer hidden units first; diverged last)."""
    fitness = np.nan_to_num(controllers.fitness[which], nan=-np.inf)
    return which[np.lexsort((controllers.hidden[which], -fitness))]


def _plotted(paths, world_index, envs, families, moving, everyone, shown, robust_shown, cfg) -> PlottedPaths:
    """The plotted paths: the `num_trajectories` fittest controllers of the headline reading in the evolution
    environment and the moving source; its fittest in each other robustness environment."""
    count = cfg.evaluation.num_trajectories
    first = lambda i: int(np.argmax(world_index == i))  # noqa: E731  (an environment's first episode column)
    panel = lambda i, which: PathPanel(envs[i].name, envs[i].world, paths[which, first(i)])  # noqa: E731
    labels = {
        "tests": _labels(everyone, shown[:count]),
        "robustness": _labels(everyone, robust_shown[:1]),
        "moving_source": _labels(everyone, robust_shown[:count]),
    }
    robust = {family: () for family in ("start_positions", "obstacles")}
    moving_panel = None
    if robust_shown.size:
        robust = {family: tuple(panel(i, robust_shown[:1]) for i in families[family]) for family in robust}
        if moving is not None:
            world = moving[2][0]
            moving_panel = PathPanel(world.name, world.world, moving[1][robust_shown[:count], 0])
    tests = panel(families["tests"][0], shown[:count])
    return PlottedPaths(tests, robust["start_positions"], robust["obstacles"], moving_panel, labels)


def _labels(controllers: Controllers, which: np.ndarray) -> list[str]:
    """Each controller as a legend names it: its run (from 1) and its hidden units."""
    return [f"run {controllers.run[i] + 1}, {controllers.hidden[i]} hidden" for i in which]


def _controller_rows(stats, world_index, envs, moving, everyone: Controllers, member_of: dict) -> list[dict]:
    """One row per final member (controllers.csv): who it is, which readings hold it, and its episodes and
    successes in each family (runs counted from 1, as in report.md); the moving source's, as Table 8 counts
    them, one episode per spot of each 300 s run."""
    reached = np.isfinite(stats.first_reach_s[..., 0]) & ~stats.diverged
    families = [e.family for e in envs]
    rows = []
    for i in range(everyone.run.size):
        row = {
            "run": int(everyone.run[i]) + 1,
            "member": int(everyone.member[i]),
            "hidden": int(everyone.hidden[i]),
            "fitness": float(everyone.fitness[i]) if np.isfinite(everyone.fitness[i]) else None,  # None: diverged
            **{f"in_{name}": int(mask[i]) for name, mask in member_of.items()},
        }
        for family in dict.fromkeys(families):
            columns = np.array([families[j] == family for j in world_index])
            row[f"{family}_episodes"] = int(columns.sum())
            row[f"{family}_successes"] = int(reached[i, columns].sum())
        if moving is not None:
            found = np.isfinite(moving[0].first_reach_s[i]) & ~moving[0].diverged[i][:, None]  # (trials, spots)
            row["moving_source_episodes"], row["moving_source_successes"] = int(found.size), int(found.sum())
        rows.append(row)
    return rows


def _average(rows: list[dict]) -> dict:
    """Mean over runs of success rate and time taken (runs without any success have no time)."""
    times = [r["time_taken_s"] for r in rows if r["time_taken_s"] is not None and r["episodes"]]
    rates = [r["success_rate"] for r in rows if r["episodes"]]
    return {
        "success_rate": float(np.mean(rates)) if rates else None,
        "time_taken_s": float(np.mean(times)) if times else None,
    }
