"""The sanity check behind mjx-khepera sanity: many random-genome episodes in every start pose and obstacle
variant, checked for NaN, divergence and wall penetration."""

from __future__ import annotations

import dataclasses
import time

import jax
import jax.numpy as jnp
import numpy as np

from mjx_khepera._src.config import penetration_bound_m, shift_names
from mjx_khepera._src.control.network import NUM_OUTPUTS
from mjx_khepera._src.episode.rollout import make_evaluator
from mjx_khepera._src.experiment import load_experiment
from mjx_khepera._src.experiment.progress import Progress
from mjx_khepera._src.sim.arena import deepest_penetration, make_world, mjx_model, path_clearance, stack_worlds
from mjx_khepera._src.tasks import task_of
from pde.genome import init_population


def variant_worlds(env, shift: float):
    """Every named start pose in every obstacle variant, and without obstacles."""
    worlds = [
        make_world(env, start=s, obstacle_shift=d) for s in env.arena.start_poses for d in shift_names(shift).values()
    ]
    worlds += [make_world(env, start=s, obstacles=False) for s in env.arena.start_poses]
    return stack_worlds(worlds)


def sanity_check(
    config: str | None, episodes: int, episode_s: float, seed: int, progress: Progress | None = None
) -> dict:
    """The check's result; `passed`: no non-finite fitness, no diverged world, and the deepest penetration below
    the config's bound (`penetration_bound_m`: validity.max_penetration_steps steps' advance)."""
    progress = progress or Progress(0, enabled=False)
    cfg = load_experiment(config, [f"env.sim.episode_s={episode_s}"])
    env = cfg.env
    worlds = variant_worlds(env, cfg.evaluation.obstacle_shift_m)
    n_worlds = worlds.start_pose.shape[0]
    index = np.arange(episodes) % n_worlds
    batch = jax.tree.map(lambda x: jnp.asarray(x)[index], worlds)
    genomes = init_population(
        jax.random.key(seed), episodes, task_of(env).num_inputs, env.controller.num_hidden, NUM_OUTPUTS
    )
    genomes = genomes._replace(w_out=genomes.w_out * 3.0)  # drive hard, into walls
    evaluate = make_evaluator(env, record_every=4)
    progress.phase(f"{episodes} random-genome episodes of {episode_s:g} s in {n_worlds} worlds (compiling first)")
    start = time.perf_counter()
    stats, paths = jax.block_until_ready(evaluate(jax.random.key(seed + 1), mjx_model(env), genomes, batch))
    seconds = time.perf_counter() - start
    paths = np.asarray(paths)
    gaps = path_clearance(paths[..., :2], np.asarray(batch.obstacle_xy), env.arena).min(-1)  # per episode
    progress.phase(f"checked in {seconds:.1f} s")
    radius = env.robot.body_radius
    penetration, bound = deepest_penetration(gaps, radius), penetration_bound_m(cfg)
    non_finite, diverged = int((~np.isfinite(np.asarray(stats.fitness))).sum()), int(np.asarray(stats.diverged).sum())
    return {
        "passed": non_finite == 0 and diverged == 0 and penetration < bound,
        "device": str(jax.devices()[0].device_kind),
        "behaviour": env.task.behaviour,
        "episodes": episodes,
        "episode_s": episode_s,
        "worlds": n_worlds,
        "seconds": seconds,
        "non_finite_fitness": non_finite,
        "non_finite_poses": int((~np.isfinite(paths)).sum()),
        "diverged": diverged,
        "max_penetration_m": penetration,
        "penetration_bound_m": bound,
        "episodes_touching": int((gaps < radius + 2e-3).sum()),
        "sim": dataclasses.asdict(env.sim),
    }
