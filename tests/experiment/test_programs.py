"""An experiment's eager work moved into one compiled program each, or into numpy (271 programs a smoke run before,
24 now): each moved computation gives the same bits as the operation-by-operation one it replaced, on this CPU."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

import pde
from mjx_khepera._src.episode.rollout import broadcast_batch
from mjx_khepera._src.evolution import generation, settings
from mjx_khepera._src.experiment import assess, load_experiment
from mjx_khepera._src.sim import env
from mjx_khepera._src.sim.arena import make_world

TINY = ["optimiser.population=6", "optimiser.repeats=3", "env.task.behaviour=phototaxis", "env.arena.start=random",
        "env.arena.source=[TR_CORNER]"]  # fmt: skip


def same(a, b) -> None:
    plain = lambda x: jax.random.key_data(x) if jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key) else x  # noqa: E731
    for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b), strict=True):
        np.testing.assert_array_equal(np.asarray(plain(x)), np.asarray(plain(y)))


def test_the_run_starts_program_draws_the_eager_poses():
    cfg = load_experiment("configs/smoke.yaml", TINY)
    keys = jnp.stack([jax.random.key(s) for s in (0, 1, 2)])
    radius = jnp.full((3,), 0.15, jnp.float32)
    world = jax.tree.map(jnp.asarray, make_world(cfg.env, obstacles=False))

    def eager_one(key, r):
        ks = jax.random.split(jax.random.fold_in(key, 3), 4)
        return jax.vmap(lambda k: env.random_pose(k, world, r, cfg.env))(ks)

    with jax.disable_jit():
        eager = jax.vmap(eager_one)(keys, radius)
    same(settings._run_starts_program(cfg.env, 4)(keys, radius), eager)


def test_the_initial_populations_program_is_the_eager_one():
    cfg = load_experiment("configs/smoke.yaml", TINY)
    plan = settings.run_plan(cfg)
    with jax.disable_jit():
        eager = generation.init_evolution(plan)
    same(generation.init_evolution(plan), eager)


def test_numpy_batches_and_reading_masks_equal_the_jax_ones():
    genomes = pde.init_population(jax.random.key(0), 5, 8, 15, 2)
    worlds = jax.tree.map(lambda x: np.stack([x, x]), make_world(load_experiment("configs/smoke.yaml").env))
    host = jax.tree.map(np.asarray, genomes)
    same(broadcast_batch(host, worlds, 1, 1), jax.jit(lambda g, w: broadcast_batch(g, w, 1, 1))(genomes, worlds))
    objectives = np.random.default_rng(0).integers(0, 4, (3, 6, 2)).astype(np.float32)
    objectives[0, 2] = np.nan
    with jax.disable_jit():
        eager = assess._reading_masks(jnp.asarray(objectives))
    same(assess.reading_masks(objectives), eager)
