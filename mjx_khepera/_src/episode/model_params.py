"""Every traced setting of an episode: the world's, the task's and the controller's groups, each built beside its
user (`sim.world_params.WorldParams`, `tasks.base.TaskParams`, `control.network.ControllerParams`).

An episode's functions take the group they read; the compiled programs take a `ModelParams` argument, so other
values never recompile, and a sweep batches its variants' params along the repeat axis. Each leaf's rank (the axes
it keeps beyond a batch's) is that of the defaults' value, so a new setting needs no rank written anywhere.
"""

from __future__ import annotations

import functools
from typing import Any, NamedTuple

import jax

from mjx_khepera._src.config import EnvConfig
from mjx_khepera._src.control.network import ControllerParams
from mjx_khepera._src.sim.world_params import WorldParams
from mjx_khepera._src.tasks import TaskParams


class ModelParams(NamedTuple):
    """One world's traced settings, by group (add leading axes for a batch)."""

    world: WorldParams
    task: TaskParams
    controller: ControllerParams


def model_params(cfg: EnvConfig) -> ModelParams:
    """The traced settings of a (full, validated) config, as float32 / bool numpy arrays."""
    return ModelParams(
        WorldParams.from_config(cfg), TaskParams.from_config(cfg), ControllerParams.from_config(cfg.controller)
    )


@functools.cache
def param_ranks() -> ModelParams:
    """Each leaf's rank for one world: that of the default config's value."""
    return jax.tree.map(lambda x: x.ndim, model_params(EnvConfig().validate()))


def broadcast_params(xp: Any, params: ModelParams, batch_shape: tuple[int, ...]) -> ModelParams:
    """params whose leading shape is a prefix of batch_shape (e.g. () or per repeat), broadcast to it."""

    def expand(x: Any, rank: int) -> Any:
        x = xp.asarray(x)
        lead = x.ndim - rank
        x = x.reshape(x.shape[:lead] + (1,) * (len(batch_shape) - lead) + x.shape[lead:])
        return xp.broadcast_to(x, tuple(batch_shape) + x.shape[len(batch_shape) :])

    return jax.tree.map(expand, params, param_ranks())
