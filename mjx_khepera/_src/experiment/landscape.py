"""The landscape check: before an evolution is spent on an objective, does the objective rank controllers by what
they are for?

A panel of reference controllers is scored under the very episodes evolution scores with (the evolution world,
random starts, noise), every controller from the same starts and noise (one key per episode, shared):
- hand-wired Braitenberg vehicles (`control.braitenberg`) over a small grid of cruise speed, gain and turn: the
  light seekers for phototaxis (two units, and one unit, the size of most of the paper's solutions), the wall
  followers for RF-localization; they show what a controller that homes in scores;
- simple exploiters: a straight dash and a wide curve at full speed, which home in only by chance;
- optionally the evolved members of finished runs (`runs`): what the search found under its own objective.

For each controller: the objective's mean (the fitness evolution maximises), the success rate (reaching the
source's success radius, and for phototaxis also the lamp's saturation radius, the distance inside which every
light reading is at its brightest) and the time taken. Per setting: the rank correlation of fitness and success
over the panel and a verdict. The objective *points at the source* where both hold: Spearman's rho >= 0.5, and the
fittest controller's success lies within 10 points of the panel's best. A sweep of traced settings
(`--set 'sweep=[...]'`) scores every reading in one compiled program.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import zipfile
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

import pde
from mjx_khepera._src.config import ConfigError, EnvConfig, ExperimentConfig, static_part, variants
from mjx_khepera._src.control import braitenberg
from mjx_khepera._src.episode.model_params import model_params
from mjx_khepera._src.episode.rollout import evaluate_with_keys
from mjx_khepera._src.experiment.assess import reading_masks
from mjx_khepera._src.experiment.records import read_genomes
from mjx_khepera._src.files import npz_fault
from mjx_khepera._src.reporting.landscape_results import HandWiredCeiling, LandscapeSetting, PanelRow
from mjx_khepera._src.sim.arena import make_world, mjx_model
from mjx_khepera._src.tasks import success_radius

RHO_MIN, WITHIN_POINTS = 0.5, 10.0  # the verdict's two thresholds (rank correlation; points of success)
EPISODES = 24  # per controller: a success rate to about +-10 points
MEMBERS = ("fittest", "paper")  # which evolved members of a run join the panel: its fittest, or step 3.2's set
LAMP_TASKS = ("phototaxis",)  # tasks whose source is a lamp: success within its saturation radius is reported too


@dataclasses.dataclass(frozen=True)
class Controller:
    name: str
    kind: str  # "hand-wired", "exploiter" or "evolved"
    genome: pde.MaskedNetwork


def hand_wired(env: EnvConfig) -> list[Controller]:
    """The task's hand-wired vehicles over a grid, and the two exploiters, built for this config's network."""
    panel = []
    if env.task.behaviour == "phototaxis":
        grid = [(c, g, t) for c in (0.6, 0.9) for g in (10.0, 20.0) for t in (6.0, 12.0)]
        grid += [(0.95, 20.0, 12.0), (0.99, 20.0, 12.0)]
        for cruise, gain, turn in grid:
            genome = braitenberg.light_seeker(env, gain, turn, (cruise, cruise))
            panel.append(
                Controller(f"light seeker (cruise {cruise:g}, gain {gain:g}, turn {turn:g})", "hand-wired", genome)
            )
        if env.controller.biases:  # the one-unit seeker sets its cruise with the output biases
            for cruise, turn in ((0.6, 6.0), (0.9, 6.0), (0.9, 12.0)):
                genome = braitenberg.one_unit_seeker(env, 10.0, turn, (cruise, cruise))
                name = f"one-unit light seeker (cruise {cruise:g}, gain 10, turn {turn:g})"
                panel.append(Controller(name, "hand-wired", genome))
    elif env.task.behaviour == "rf_localization":
        for cruise in ((0.75, 0.9), (0.5, 0.7)):
            for gain in (4.0, 8.0):
                genome = braitenberg.wall_follower(env, gain, 12.0, cruise)
                panel.append(
                    Controller(
                        f"wall follower (cruise {cruise[0]:g}/{cruise[1]:g}, gain {gain:g})", "hand-wired", genome
                    )
                )
    full = 0.95
    for name, cruise in (("straight dash", (full, full)), ("wide curve", (full, 0.8 * full))):
        panel.append(Controller(name, "exploiter", braitenberg.vehicle(env, [], cruise)))
    return panel


def evolved(runs: list[Path], members: str) -> list[Controller]:
    """Each finished run's fittest member, or its step-3.2 set, from its genomes.npz (each run of a sweep)."""
    panel = []
    for folder in runs:
        path = Path(folder) / "genomes.npz"
        try:
            population, objectives = read_genomes(path)
        except (zipfile.BadZipFile, EOFError, KeyError, ValueError, OSError) as error:
            raise ConfigError(f"{path}: {npz_fault(error)}") from None
        if members == "fittest":
            fitness = np.where(np.isfinite(objectives[..., 0]), -objectives[..., 0], -np.inf)
            mask = np.zeros(fitness.shape, bool)
            mask[np.arange(len(fitness)), np.argmax(fitness, axis=1)] = True
        else:
            mask = reading_masks(objectives)["paper"]
        for run, member in zip(*np.nonzero(mask)):
            genome = jax.tree.map(lambda x: jnp.asarray(x[run, member]), population)
            panel.append(Controller(f"{Path(folder).name} run {run + 1} member {member}", "evolved", genome))
    return panel


def saturation_radius(env: EnvConfig) -> float:
    """m: inside this distance a sensor facing the lamp reads the table's brightest value (0 where it never does)."""
    sensors = env.sensors
    brightest = sensors.light_table[-1][0]  # irradiance at the table's last row
    a1, a2, a3 = sensors.light_attenuation
    ratio = (sensors.light_ambient + sensors.light_intensity) / brightest  # a1 + a2 d + a3 d^2 at saturation
    if a3 > 0:
        root = a2**2 - 4 * a3 * (a1 - ratio)
        return max(0.0, (-a2 + math.sqrt(root)) / (2 * a3)) if root >= 0 else 0.0
    return max(0.0, (ratio - a1) / a2) if a2 > 0 else (math.inf if ratio >= a1 else 0.0)


def panel_size(cfg: ExperimentConfig, args: tuple[str, ...] = ()) -> int:
    """Episodes of one landscape call (for a campaign's estimate): variants x controllers x episodes x radii."""
    count = len(hand_wired(cfg.env)) + 40 * ("--runs" in args)
    return len(variants(cfg)) * count * EPISODES * (2 if cfg.behaviour in LAMP_TASKS else 1)


def landscape(
    cfg: ExperimentConfig, runs: list[Path], members: str = "fittest", episodes: int = EPISODES, seed: int = 0
) -> list[LandscapeSetting]:
    """Every variant's panel, scored in one program per success radius (`variant_result`)."""
    versions, entries = variants(cfg), list(cfg.sweep) or [{}]
    panels = [hand_wired(v.env) + evolved(runs, members) for v in versions]
    stack = lambda trees: jax.tree.map(lambda *x: jnp.stack(x), *trees)  # noqa: E731
    genomes = stack([stack([c.genome for c in panel]) for panel in panels])
    lamp = cfg.behaviour in LAMP_TASKS
    radii = [(success_radius(v.env), saturation_radius(v.env) if lamp else None) for v in versions]
    scored = []
    for which in (0, 1) if lamp else (0,):  # the success radius, then the lamp's saturation radius
        envs = [_with_radius(v.env, r[which]) for v, r in zip(versions, radii)]
        scored.append(_score(cfg.env, envs, genomes, episodes, seed))
    pick = lambda tree, i: jax.tree.map(lambda x: x[i], tree)  # noqa: E731
    return [
        variant_result(entries[i], panels[i], radii[i], *(pick(s, i) for s in scored)) for i in range(len(versions))
    ]


def _with_radius(env: EnvConfig, radius: float) -> EnvConfig:
    radius = radius if 0 < radius < math.inf else success_radius(env)
    return dataclasses.replace(env, task=dataclasses.replace(env.task, success_radius=radius))


def _score(base: EnvConfig, envs: list[EnvConfig], genomes: pde.MaskedNetwork, episodes: int, seed: int):
    """(V, C, N) episode stats: variant v's params for its row, episode n's key shared by every controller."""
    num_v, num_c = genomes.hidden_mask.shape[:2]
    params = jax.tree.map(lambda *p: jnp.stack([jnp.asarray(x) for x in p]), *[model_params(e) for e in envs])
    world = jax.tree.map(jnp.asarray, make_world(base, obstacles=False))
    batch = (num_v, num_c, episodes)
    worlds = jax.tree.map(lambda x: jnp.broadcast_to(x, batch + x.shape), world)
    g = jax.tree.map(lambda x: jnp.broadcast_to(x[:, :, None], batch + x.shape[2:]), genomes)
    keys = jnp.broadcast_to(jax.random.split(jax.random.key(seed), episodes), batch)
    stats, _ = _evaluator(static_part(base))(keys, mjx_model(base), g, worlds, params)
    return jax.tree.map(np.asarray, stats)


@functools.lru_cache(maxsize=4)
def _evaluator(cfg: EnvConfig):
    return jax.jit(functools.partial(evaluate_with_keys, cfg=cfg))


def variant_result(overrides: dict, panel: list[Controller], radii, stats, wide=None) -> LandscapeSetting:
    """One setting's rows (per controller) and its summary: rank correlation, the fittest's success, verdict.
    `wide`: the same episodes scored at the lamp's saturation radius (None without a lamp)."""
    reached = np.isfinite(stats.first_reach_s[..., 0])
    fitness = np.nanmean(np.where(stats.diverged, np.nan, stats.fitness), axis=-1)
    success = 100.0 * reached.mean(axis=-1)
    wide_success = 100.0 * np.isfinite(wide.first_reach_s[..., 0]).mean(axis=-1) if wide is not None else None
    times = np.where(reached, stats.first_reach_s[..., 0], np.nan)
    rows = tuple(
        PanelRow(
            controller=c.name,
            kind=c.kind,
            fitness=float(fitness[i]),
            success_rate=float(success[i]),
            success_rate_saturation=float(wide_success[i]) if wide is not None else None,
            time_s=float(np.nanmean(times[i])) if reached[i].any() else None,
        )
        for i, c in enumerate(panel)
    )
    rho = spearman(fitness, success)
    fittest = int(np.nanargmax(fitness))
    quarter = max(1, len(panel) // 4)
    fittest_quarter = float(np.mean(success[np.argsort(-np.nan_to_num(fitness, nan=-np.inf))[:quarter]]))
    best_quarter = float(np.mean(np.sort(success)[::-1][:quarter]))
    kinds = np.array([c.kind for c in panel])
    evolved = kinds == "evolved"
    return LandscapeSetting(
        overrides=dict(overrides),
        success_radius_m=radii[0],
        saturation_radius_m=radii[1],
        spearman_rho=rho,
        spearman_rho_evolved=spearman(fitness[evolved], success[evolved]) if evolved.sum() > 2 else None,
        fittest=rows[fittest],
        fittest_quarter_success_rate=fittest_quarter,
        best_quarter_success_rate=best_quarter,
        hand_wired_fitness=float(np.nanmax(np.where(kinds == "hand-wired", fitness, np.nan))),
        points_at_source=bool(rho >= RHO_MIN and fittest_quarter >= best_quarter - WITHIN_POINTS),
        rows=rows,
    )


def spearman(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman's rank correlation (ties take their mean rank); NaN where either side is constant."""
    rx, ry = _ranks(np.asarray(x, float)), _ranks(np.asarray(y, float))
    if np.std(rx) == 0 or np.std(ry) == 0:
        return float("nan")
    return float(np.corrcoef(rx, ry)[0, 1])


def _ranks(x: np.ndarray) -> np.ndarray:
    order = np.argsort(x, kind="stable")
    ranks = np.empty(len(x))
    ranks[order] = np.arange(len(x), dtype=float)
    for value in np.unique(x):  # ties: their mean rank
        tied = x == value
        ranks[tied] = ranks[tied].mean()
    return ranks


def hand_wired_ceiling(cfg: ExperimentConfig, episodes: int = 64, seed: int = 0) -> HandWiredCeiling | None:
    """The best hand-wired vehicle of the task's grid (highest success, then shortest time) on the evolution
    world's episodes: what a controller that homes in achieves in this model, beside the evolved figures. None for
    a task without hand-wired vehicles."""
    one = dataclasses.replace(cfg, sweep=())
    result = landscape(one, [], episodes=episodes, seed=seed)[0]
    wired = [r for r in result.rows if r.kind == "hand-wired"]
    if not wired:
        return None
    best = max(wired, key=lambda r: (r.success_rate, -(r.time_s or math.inf)))
    return HandWiredCeiling(**dataclasses.asdict(best), episodes=episodes, seed=seed)
