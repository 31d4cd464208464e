"""`make(task, **overrides)`: one task's world, ready to reset, step and evaluate, as a researcher meets it.

    env = mjx_khepera.make("phototaxis", sim__episode_s=6.4)   # "__" stands for "." in a config key
    state = env.reset(jax.random.key(0))                        # a State: physics, obs, reward, done, metrics
    state = env.step(jax.random.key(1), state, env.act(genome, state.obs))
    stats, paths = env.evaluate(jax.random.key(2), genomes, record_every=8)   # any batch shape, one jitted call

`reset` and `step` are mujoco_playground's shape; they run the control step the batched rollout runs
(`episode.step`), so a robot stepped by hand scores as its episode in `evaluate` does (the very episode with noise
off; with noise on, the two split their keys each their own way).

Everything is pure: an `Environment` holds the config, the compiled model and the traced settings, and its
functions were jitted when it was made (for the config's static part, so environments that differ only in traced
settings share them). Arguments are checked where they come in, from their shapes and types only (so the checks
hold under jit, vmap and scan too): a wrong one is a TypeError or ValueError naming the argument, what it must be
and what was given, never an error from deep inside JAX.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from mujoco import mjx

import pde
from mjx_khepera._src.config import EnvConfig, apply_overrides, from_dict, static_part, to_dict
from mjx_khepera._src.config.checks import did_you_mean
from mjx_khepera._src.config.serialise import yaml_text
from mjx_khepera._src.control.network import NUM_OUTPUTS, control
from mjx_khepera._src.episode import rollout
from mjx_khepera._src.episode.model_params import ModelParams, model_params
from mjx_khepera._src.episode.rollout import EpisodeStats, make_evaluator
from mjx_khepera._src.episode.step import State
from mjx_khepera._src.sim.arena import World, make_world, mjx_model
from mjx_khepera._src.tasks import Task, get


@dataclasses.dataclass(frozen=True)
class Environment:
    """A task's world. Make one with `make`; its fields are not to be changed (make another)."""

    cfg: EnvConfig
    task: Task
    model: mjx.Model
    params: ModelParams
    _reset: Callable = dataclasses.field(repr=False)
    _step: Callable = dataclasses.field(repr=False)
    _evaluate: Callable = dataclasses.field(repr=False)

    def __repr__(self) -> str:  # short: the MJX model alone prints as tens of thousands of characters
        c = self.cfg
        return (
            f"Environment(task={self.task.name!r}, inputs={self.task.num_inputs}, hidden={c.controller.num_hidden}, "
            f"episode_s={c.sim.episode_s:g}, noise={c.sim.noise}, obstacles={len(c.arena.obstacles)})"
        )

    def world(self, start: str | None = None, obstacles: bool = False, **kwargs: Any) -> World:
        """A world variant (arena.make_world): a named start or "random", obstacles placed or parked, ..."""
        return make_world(self.cfg, start=start, obstacles=obstacles, **kwargs)

    def reset(self, key: jax.Array, world: World | None = None) -> State:
        """The robot at rest at the world's start (default: the task's evolution world), sensing it: a `State`
        whose `obs` are the network's inputs (jitted)."""
        check_key(key, "reset")
        if world is not None:
            check_world(world, (), "reset", "world")
        world = jax.tree.map(jnp.asarray, self.world() if world is None else world)
        return self._reset(*jax.random.split(key), self.model, world, self.params)

    def step(self, key: jax.Array, state: State, command: jax.Array) -> State:
        """One control period with wheel commands (2,) in [-1, 1]: the next `State`, with the step's `reward` (the
        task's score), `done` and `metrics` (fitness terms, encoders, whether it ended at the source) (jitted)."""
        check_key(key, "step")
        _check_state(state, "step")
        if not _is_array(command) or jnp.shape(command) != (NUM_OUTPUTS,):
            raise ValueError(f"step: command must be an array of the wheel commands, shape ({NUM_OUTPUTS},), got "
                             f"{_shape(command)}")  # fmt: skip
        if not jnp.issubdtype(command.dtype, jnp.floating):
            raise TypeError(f"step: command must be floating point (wheel commands in [-1, 1]), got {command.dtype}")
        if _concrete(command) and not np.isfinite(np.asarray(command)).all():
            raise ValueError(f"step: command must be finite (wheel commands in [-1, 1]), got {np.asarray(command)}")
        return self._step(*jax.random.split(key), self.model, state, command, self.params)

    def act(self, genome: pde.MaskedNetwork, inputs: jax.Array) -> jax.Array:
        """A network's wheel commands for inputs (the config's network family)."""
        check_genomes(genome, self.task.num_inputs, self.cfg.controller.num_hidden, "act")
        if not _is_array(inputs) or tuple(inputs.shape[-1:]) != (self.task.num_inputs,):
            raise ValueError(f"act: inputs must be an array of the network's inputs, shape (..., "
                             f"{self.task.num_inputs}) for this task, got {_shape(inputs)}")  # fmt: skip
        return control(jnp, genome, inputs, self.params.controller)

    def init_population(self, key: jax.Array, size: int, min_hidden: int = 1) -> pde.MaskedNetwork:
        """`size` random networks for this task (the paper's step 2.0)."""
        num_hidden = self.cfg.controller.num_hidden
        check_key(key, "init_population")
        _check_int(size, "init_population: size", 1, MAX_MEMBERS)
        _check_int(min_hidden, "init_population: min_hidden", 0, num_hidden)
        return pde.init_population(key, size, self.task.num_inputs, num_hidden, NUM_OUTPUTS, min_hidden=min_hidden)

    def evaluate(
        self, key: jax.Array, genomes: pde.MaskedNetwork, worlds: World | None = None, record_every: int = 0
    ) -> tuple[EpisodeStats, jax.Array | None]:
        """One episode per genome (any leading batch shape), in one jitted call. worlds: of the genomes' batch
        shape, or one world for all (default: the task's evolution world)."""
        check_key(key, "evaluate")
        batch = check_genomes(genomes, self.task.num_inputs, self.cfg.controller.num_hidden, "evaluate")
        _check_int(record_every, "evaluate: record_every", 0, None)
        if worlds is not None:
            check_world(worlds, batch, "evaluate", "worlds")
        world = jax.tree.map(jnp.asarray, self.world() if worlds is None else worlds)
        if world.start_pose.shape[:-1] != batch:
            world = jax.tree.map(lambda x: jnp.broadcast_to(x, batch + x.shape), world)
        placed = on_devices_of(genomes, (key, self.model, world, self.params), "evaluate")
        key, model, world, params = placed
        return self._evaluate(record_every)(key, model, genomes, world, params)


# The most networks init_population makes at once: 10^6 of the paper's (about 200 floats each) are about 1 GB;
# larger asks are refused before anything is allocated.
MAX_MEMBERS = 1_000_000


def make(task: str, **overrides: Any) -> Environment:
    """The task's world (its `default_env`, run as this task whatever behaviour that names) with overrides of any
    EnvConfig key, "__" standing for "."."""
    if not isinstance(task, str):
        raise TypeError(f"make: task must be a registered task's name (a str), got {type(task).__name__} {task!r}")
    spec = get(task, "make: task")
    default = spec.default_env()
    _check_override_names(task, default, overrides)
    settings = [f"task.behaviour={_text(task)}"] + [f"{k.replace('__', '.')}={_text(v)}" for k, v in overrides.items()]
    data = apply_overrides(to_dict(default), settings)
    cfg = from_dict(EnvConfig, data, "env").validate()
    get(cfg.task.behaviour)
    evaluator = functools.lru_cache(maxsize=4)(lambda every: make_evaluator(cfg, every))
    reset, step = (jax.jit(functools.partial(f, cfg=static_part(cfg))) for f in (rollout.reset, rollout.transition))
    return Environment(cfg, get(cfg.task.behaviour), mjx_model(cfg), model_params(cfg), reset, step, evaluator)


def _check_override_names(task: str, default: EnvConfig, overrides: dict) -> None:
    """A ValueError for an override that names no section of the env (with the section that has such a setting:
    episode_s -> sim__episode_s), or that would make this task another (task__behaviour)."""
    sections = {
        f.name: {g.name for g in dataclasses.fields(getattr(default, f.name))} for f in dataclasses.fields(default)
    }
    for name in overrides:
        first = name.split("__")[0]
        if first not in sections:
            owners = [s for s, fields in sections.items() if first in fields]
            hint = f" (did you mean {owners[0]}__{first}?)" if owners else did_you_mean(first, sections)
            raise ValueError(f"make: {name!r} is not a setting{hint}; a setting is SECTION__NAME, SECTION one of "
                             f"{sorted(sections)}")  # fmt: skip
    behaviour = overrides.get("task__behaviour", task)
    if behaviour != task:
        raise ValueError(
            f"make: task__behaviour={behaviour!r} would swap the task {task!r}; make({behaviour!r}) makes it"
        )


def _text(value: Any) -> str:
    try:
        return yaml_text(value)
    except (TypeError, ValueError):
        raise TypeError(f"make: an override must be plain data (number, string, list), got {value!r}") from None


# --- the checks at the edge (shapes and types only: they hold for tracers too) ---------------------------------


def _is_array(x: Any) -> bool:
    return isinstance(x, (jax.Array, np.ndarray)) or hasattr(x, "shape") and hasattr(x, "dtype")


def _shape(x: Any) -> str:
    return f"shape {tuple(x.shape)}" if _is_array(x) else f"{type(x).__name__} {x!r}"[:80]


def check_key(key: Any, where: str) -> None:
    """A JAX random key: one typed key (jax.random.key(seed)) or one legacy uint32 (2,) key (PRNGKey)."""
    ok = _is_array(key) and (
        (jax.dtypes.issubdtype(key.dtype, jax.dtypes.prng_key) and key.shape == ())
        or (key.dtype == jnp.uint32 and key.shape == (2,))
    )
    if not ok:
        given = f"dtype {key.dtype}, {_shape(key)}" if _is_array(key) else _shape(key)
        raise TypeError(f"{where}: key must be one JAX random key, e.g. jax.random.key(0), got {given}")


def check_genomes(genomes: Any, num_inputs: int, num_hidden: int, where: str) -> tuple[int, ...]:
    """A MaskedNetwork of this task's sizes with any leading batch shape; returns the batch shape."""
    if not isinstance(genomes, pde.MaskedNetwork):
        raise TypeError(f"{where}: genomes must be a pde.MaskedNetwork (env.init_population), got {_shape(genomes)}")
    want = {
        "w_in": (num_inputs, num_hidden),
        "w_out": (num_hidden, NUM_OUTPUTS),
        "hidden_mask": (num_hidden,),
        "b_hidden": (num_hidden,),
        "b_out": (NUM_OUTPUTS,),
    }
    for name in pde.MaskedNetwork._fields:  # integer weights would be rounded by every variation step
        value, kind = getattr(genomes, name), (jnp.bool_ if name == "hidden_mask" else jnp.floating)
        if _is_array(value) and not jnp.issubdtype(value.dtype, kind):
            words = "booleans" if name == "hidden_mask" else "floating point"
            raise TypeError(f"{where}: genomes.{name} must be {words} (as env.init_population's), got {value.dtype}")
    for name in ("w_in", "w_out", "b_hidden", "b_out"):  # a NaN weight would score NaN: worst, silently
        value = getattr(genomes, name)
        if _is_array(value) and not isinstance(value, jax.core.Tracer) and not np.all(np.isfinite(np.asarray(value))):
            raise ValueError(f"{where}: genomes.{name} must be finite, got NaN or inf in it")
    leaf = genomes.hidden_mask
    if not _is_array(leaf) or leaf.ndim < 1:
        raise ValueError(f"{where}: genomes.hidden_mask must have shape (..., {num_hidden}), got {_shape(leaf)}")
    batch = tuple(leaf.shape[:-1])
    for name, tail in want.items():
        value = getattr(genomes, name)
        if not _is_array(value) or tuple(value.shape) != batch + tail:
            shape = ", ".join(map(str, ("...", *tail))) if not batch else ", ".join(map(str, batch + tail))
            raise ValueError(
                f"{where}: genomes.{name} must have shape ({shape}) for this task ({num_inputs} inputs, "
                f"{num_hidden} hidden units, {NUM_OUTPUTS} outputs), got {_shape(value)}"
            )
    return batch


def check_world(world: Any, batch: tuple[int, ...], where: str, name: str) -> None:
    """A `World` (env.world, or stacked: mjx_khepera.stack_worlds), one world or of the batch shape `batch`."""
    if not isinstance(world, World):
        raise TypeError(f"{where}: {name} must be a World (env.world(...); several: mjx_khepera.stack_worlds), "
                        f"got {_shape(world)}")  # fmt: skip
    pose = world.start_pose
    lead = tuple(np.shape(pose)[:-1]) if _is_array(pose) else None
    if lead not in {(), batch}:
        allowed = "one world" if batch == () else f"one world or a batch of shape {batch}, the genomes'"
        raise ValueError(f"{where}: {name} must be {allowed}, got a batch of shape {lead}")


def _concrete(x: Any) -> bool:
    """Whether x holds values now (not a tracer under jit, vmap or scan)."""
    return not isinstance(x, jax.core.Tracer)


def on_devices_of(genomes: pde.MaskedNetwork, others: tuple, where: str) -> tuple:
    """`others` replicated onto the devices that hold the genomes, so that every layout JAX allows is served: the
    default device, another one, a batch sharded over several (the compiled program follows the genomes). Genomes
    whose arrays lie on different devices are refused in one line; tracers are left as they are."""
    leaves = jax.tree.leaves(genomes)
    if not all(isinstance(x, jax.Array) and _concrete(x) for x in leaves):
        return others
    sets = {frozenset(x.sharding.device_set) for x in leaves}
    if len(sets) > 1:
        raise ValueError(f"{where}: the genomes' arrays lie on different devices ({_devices(sets)}); put them on one "
                         "device, or shard them all alike (jax.device_put)")  # fmt: skip
    (devices,) = sets
    if devices == {jax.devices()[0]}:
        return others  # where everything is already
    mesh = jax.sharding.Mesh(np.array(sorted(devices, key=lambda d: d.id)), ("devices",))
    return jax.device_put(others, jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec()))


def _devices(sets) -> str:
    return " / ".join(",".join(str(d.id) for d in sorted(s, key=lambda d: d.id)) for s in sets)


def _check_state(state: Any, where: str) -> None:
    if not isinstance(state, State):
        raise TypeError(f"{where}: state must be a State (from env.reset or env.step), got {_shape(state)}")


def _check_int(value: Any, what: str, low: int, high: int | None) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{what}: must be an integer, got {type(value).__name__} {value!r}")
    if value < low or (high is not None and value > high):
        bound = f"in [{low}, {high}]" if high is not None else f">= {low}"
        raise ValueError(f"{what}: must be {bound}, got {value}")
