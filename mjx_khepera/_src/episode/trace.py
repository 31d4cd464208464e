"""One episode with everything the robot sensed and did, every control step: for plotting readings against time.

`trace` runs the very episode `rollout.rollout` runs (the same `control_step`, the same key splits) and stacks its
`StepRecord`s instead of summing them.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
from mujoco import mjx

from mjx_khepera._src.config import EnvConfig, is_static_part, static_part
from mjx_khepera._src.episode.model_params import ModelParams, model_params
from mjx_khepera._src.episode.rollout import StepRecord, control_step, start
from mjx_khepera._src.sim.arena import World
from pde.genome import MaskedNetwork


def trace(
    key: jax.Array, model: mjx.Model, genome: MaskedNetwork, world: World, params: ModelParams, cfg: EnvConfig
) -> StepRecord:
    """The episode `rollout.rollout(key, model, genome, world, params, cfg)` runs, every step's record stacked."""
    world, params = jax.tree.map(jnp.asarray, (world, params))
    body = functools.partial(control_step, genome=genome, params=params, model=model, cfg=cfg)
    first = start(key, model, world, params, cfg)
    return jax.lax.scan(lambda c, _: body(c), first, None, length=cfg.sim.num_control_steps)[1]


def make_tracer(cfg: EnvConfig):
    """`trace` of one genome in a batch of worlds, jitted: f(keys (B,), model, genome, worlds (B, ...),
    params=None) -> StepRecord with leading (B, T) axes; params default to the config's own, shared by the batch."""
    jitted = _tracer(static_part(cfg))
    defaults = None if is_static_part(cfg) else model_params(cfg)
    return lambda keys, model, genome, worlds, params=None: jitted(
        keys, model, genome, worlds, defaults if params is None else params
    )


@functools.lru_cache(maxsize=8)
def _tracer(cfg: EnvConfig):
    return jax.jit(jax.vmap(functools.partial(trace, cfg=cfg), in_axes=(0, None, None, 0, None)))
