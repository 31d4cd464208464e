"""An experiment's runs, derived once from its config (`RunPlan`: the variants, each repeat's config, seed and
algorithm params, the tests' seed) and passed down; and what each repeat runs with, as arrays on a leading repeat
axis (`RunSettings`): a sweep's variants differ only there, so they share one compiled generation. Also the
evolution environment of a generation, whose random starts each repeat draws as its `optimiser.start_sampling`
says.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from mjx_khepera._src.config import (
    START_SAMPLINGS,
    TEST_SEED_OFFSET,
    ConfigError,
    EnvConfig,
    ExperimentConfig,
    variants,
)
from mjx_khepera._src.episode.model_params import ModelParams, model_params
from mjx_khepera._src.evolution.algorithms import algorithm_of
from mjx_khepera._src.sim import env
from mjx_khepera._src.sim.arena import World, make_world


class RunPlan(NamedTuple):
    """An experiment's runs, derived once from its config. Repeat r of variant v runs `variants[v]` from seed
    `variants[v].seed + r`; a sweep's variants follow one another along the repeat axis."""

    cfg: ExperimentConfig
    variants: tuple[ExperimentConfig, ...]  # the sweep's experiments (the config itself without a sweep)
    runs: tuple[ExperimentConfig, ...]  # each repeat's variant, in repeat order
    seeds: tuple[int, ...]  # each repeat's seed, so each repeat stands on its own
    algorithm_params: tuple[NamedTuple, ...]  # each repeat's algorithm params (`optimiser.params` over the defaults)
    tests_seed: int  # the tests' key: seed + TEST_SEED_OFFSET, apart from every repeat's seed

    @property
    def episodes(self) -> int:
        """Episodes per evaluation in the batch: the largest of the variants'."""
        return max(v.optimiser.episodes_per_evaluation for v in self.variants)

    def variant_of(self, run: np.ndarray) -> np.ndarray:
        """Each repeat index's variant index."""
        return np.asarray(run) // self.cfg.optimiser.repeats


def run_plan(cfg: ExperimentConfig) -> RunPlan:
    """The experiment's runs (its variants validated, each repeat's algorithm params built)."""
    versions = tuple(variants(cfg))
    runs = tuple(v for v in versions for _ in range(cfg.optimiser.repeats))
    seeds = tuple(v.seed + r for v in versions for r in range(cfg.optimiser.repeats))
    params = tuple(algorithm_of(v).params(v.optimiser) for v in runs)
    return RunPlan(cfg, versions, runs, seeds, params, cfg.seed + TEST_SEED_OFFSET)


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


def _stack(trees: list):
    """The trees' leaves stacked on a new leading axis, in JAX's dtypes (cast on the host: no eager program)."""

    def stack(*values):
        stacked = np.stack([np.asarray(v) for v in values])
        return jnp.asarray(stacked.astype(jax.dtypes.canonicalize_dtype(stacked.dtype)))

    return jax.tree.map(stack, *trees)


def run_settings(plan: RunPlan) -> RunSettings:
    """Every repeat's settings stacked on the repeat axis."""
    runs, episodes = plan.runs, plan.episodes
    try:
        model = _stack([model_params(v.env) for v in runs])
    except ValueError:
        raise ConfigError("config.sweep: lookup tables of every variant need the same number of rows") from None
    weight = np.array([np.arange(episodes) < v.optimiser.episodes_per_evaluation for v in runs], np.float32)
    sampling = np.array([START_SAMPLINGS.index(v.optimiser.start_sampling) for v in runs], np.int32)
    starts = _run_starts(jnp.stack([jax.random.key(s) for s in plan.seeds]), model, plan.cfg, episodes)
    return RunSettings(algorithm_params(plan), model, jnp.asarray(weight), sampling, starts)


def algorithm_params(plan: RunPlan):
    """Every repeat's algorithm params on the repeat axis (`RunSettings.algorithm`)."""
    return _stack(list(plan.algorithm_params))


def _run_starts(keys: jax.Array, model: ModelParams, cfg: ExperimentConfig, episodes: int) -> jax.Array:
    """(R, E, 3) random start poses drawn once per repeat from its seed (start_sampling "run")."""
    return _run_starts_program(cfg.env, episodes)(keys, model.task.success_radius)


@functools.lru_cache(maxsize=8)
def _run_starts_program(env_cfg: EnvConfig, episodes: int):
    """`_run_starts` as one compiled program (eager, each of its operations would be one)."""
    world = make_world(env_cfg, obstacles=False)

    def one(key: jax.Array, success_radius: jax.Array) -> jax.Array:
        keys = jax.random.split(jax.random.fold_in(key, 3), episodes)
        here = jax.tree.map(jnp.asarray, world)
        return jax.vmap(lambda k: env.random_pose(k, here, success_radius, env_cfg))(keys)

    return jax.jit(jax.vmap(one))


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
