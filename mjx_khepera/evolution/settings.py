"""What each repeat of an experiment runs with, as arrays on a leading repeat axis: a sweep's variants differ only
here, so they share one compiled generation. Also the evolution environment of a generation, whose random starts
each repeat draws as its `optimiser.start_sampling` says.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from mjx_khepera.config import START_SAMPLINGS, ConfigError, EnvConfig, ExperimentConfig, variants
from mjx_khepera.episode.model_params import ModelParams, model_params
from mjx_khepera.evolution.algorithms import algorithm_of
from mjx_khepera.sim import env
from mjx_khepera.sim.arena import World, make_world


class RunSettings(NamedTuple):
    """What each repeat runs with (every leaf has a leading repeat axis R): all traced, so a sweep's variants,
    which differ only here, share one compiled generation.

    algorithm: the algorithm's tunables; model: the world's traced settings (`ModelParams`);
    episode_weight: (R, E) 1 for the repeat's own episodes per evaluation, 0 for the padding up to the largest;
    sampling: (R,) index into START_SAMPLINGS; run_starts: (R, E, 3) the repeat's fixed random starts (used where
    sampling is "run")."""

    algorithm: object
    model: ModelParams
    episode_weight: jax.Array
    sampling: jax.Array
    run_starts: jax.Array


def run_seeds(cfg: ExperimentConfig) -> list[int]:
    """One seed per repeat: the experiment seed plus the repeat's index, so each repeat stands on its own; a sweep's
    variants follow one another along the repeat axis."""
    return [v.seed + r for v in variants(cfg) for r in range(cfg.optimiser.repeats)]


def per_run(cfg: ExperimentConfig) -> list[ExperimentConfig]:
    """The config each repeat runs (its variant's), in repeat order."""
    return [v for v in variants(cfg) for _ in range(cfg.optimiser.repeats)]


def _stack(trees: list):
    return jax.tree.map(lambda *values: jnp.asarray(np.stack(values)), *trees)


def run_settings(cfg: ExperimentConfig) -> RunSettings:
    """Every repeat's settings stacked on the repeat axis."""
    runs = per_run(cfg)
    episodes = num_episodes(cfg)
    try:
        model = _stack([model_params(v.env) for v in runs])
    except ValueError:
        raise ConfigError("config.sweep: lookup tables of every variant need the same number of rows") from None
    weight = np.array([np.arange(episodes) < v.optimiser.episodes_per_evaluation for v in runs], np.float32)
    sampling = np.array([START_SAMPLINGS.index(v.optimiser.start_sampling) for v in runs], np.int32)
    starts = _run_starts(jnp.stack([jax.random.key(s) for s in run_seeds(cfg)]), model, cfg, episodes)
    return RunSettings(
        _stack([algorithm_of(v).params(v.optimiser) for v in runs]), model, jnp.asarray(weight), sampling, starts
    )


def num_episodes(cfg: ExperimentConfig) -> int:
    """Episodes per evaluation in the batch: the largest of the variants'."""
    return max(v.optimiser.episodes_per_evaluation for v in variants(cfg))


def _run_starts(keys: jax.Array, model: ModelParams, cfg: ExperimentConfig, episodes: int) -> jax.Array:
    """(R, E, 3) random start poses drawn once per repeat from its seed (start_sampling "run")."""
    world = jax.tree.map(jnp.asarray, make_world(cfg.env, obstacles=False))

    def one(key: jax.Array, params: ModelParams) -> jax.Array:
        keys = jax.random.split(jax.random.fold_in(key, 3), episodes)
        return jax.vmap(lambda k: env.random_pose(k, world, params.task.success_radius, cfg.env))(keys)

    return jax.vmap(one)(keys, model)


def evolution_worlds(key: jax.Array, settings: RunSettings, env_cfg: EnvConfig) -> World:
    """(R, E) worlds of one generation: the evolution environment (Section IV.A/B, obstacles parked), with each
    repeat's random starts drawn as its start_sampling says. key: (R,) this generation's keys."""
    base = jax.tree.map(jnp.asarray, make_world(env_cfg, obstacles=False))
    episodes = settings.episode_weight.shape[1]

    def one(key: jax.Array, model: ModelParams, sampling: jax.Array, run_starts: jax.Array) -> World:
        keys = jax.random.split(jax.random.fold_in(key, 7), episodes)
        shared = jax.vmap(lambda k: env.random_pose(k, base, model.task.success_radius, env_cfg))(keys)
        fixed = jnp.where(sampling == START_SAMPLINGS.index("run"), run_starts, shared)
        drawn = base.random_start & (sampling != START_SAMPLINGS.index("episode"))
        start = jnp.where(drawn, fixed, base.start_pose)
        random = jnp.broadcast_to(base.random_start & ~drawn, (episodes,))
        tile = lambda x: jnp.broadcast_to(x, (episodes,) + x.shape)  # noqa: E731
        return World(start, random, tile(base.obstacle_xy), tile(base.source_xy))

    return jax.vmap(one)(key, settings.model, settings.sampling, settings.run_starts)
