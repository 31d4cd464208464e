"""Evolution on the device: every repeat's population rolled out and stepped by PDE-EMO in one jitted call.

The objectives of the paper (Section III): maximise the behaviour fitness (formula 1 or 2), minimise the hidden
units used (formula 3); `pde` minimises, so a member's objectives are (-fitness, hidden units). A world that
diverged has NaN fitness, which `pde` ranks worst: it is never averaged into a score. Python only loops over
device calls (`generation` is one jitted step of all repeats; `make_generations` runs several in one call), so it
can log and checkpoint between them.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import NamedSharding, PartitionSpec
from mujoco import mjx

import pde
from mjx_khepera._src.config import EnvConfig, ExperimentConfig, static_part
from mjx_khepera._src.control.network import NUM_OUTPUTS
from mjx_khepera._src.episode.rollout import device_mesh, evaluate_with_keys
from mjx_khepera._src.evolution.algorithms import ALGORITHMS, algorithm_of
from mjx_khepera._src.evolution.settings import RunPlan, RunSettings, algorithm_params, evolution_worlds, run_plan
from mjx_khepera._src.sim.arena import mjx_model
from mjx_khepera._src.tasks import task_of
from pde.algorithm import Algorithm


class Evolution(NamedTuple):
    """All repeats at once (every leaf has a leading repeat axis).

    key: next generation's PRNG key per repeat; population: the members to evaluate next;
    evaluated / objectives: the last evaluated population and its (pop, 2) objectives (-fitness, hidden);
    generation: evaluations done so far; state: the algorithm's own state (empty for PDE, see pde.baselines).
    """

    key: jax.Array
    population: pde.MaskedNetwork
    evaluated: pde.MaskedNetwork
    objectives: jax.Array
    generation: jax.Array
    state: object


def hypervolume_reference(num_hidden: int) -> jnp.ndarray:
    """(-fitness, hidden): fitness 0 and one hidden unit more than the maximum bound the measured region."""
    return jnp.array([0.0, num_hidden + 1.0])


def evaluation_batch(keys: jax.Array, population: pde.MaskedNetwork, settings: RunSettings, env_cfg: EnvConfig):
    """A generation's episodes, (repeats, pop, episodes): their keys, genomes and worlds. keys: (repeats,), one
    per repeat, split into one per episode, so a repeat's scores do not depend on the others (nor on the device
    count)."""
    k_worlds, k_episodes = jnp.moveaxis(jax.vmap(jax.random.split)(keys), 1, 0)
    shape = population.hidden_mask.shape[:2] + settings.episode_weight.shape[1:]  # (repeats, pop, episodes)
    genomes = jax.tree.map(lambda x: jnp.broadcast_to(x[:, :, None], shape + x.shape[2:]), population)
    worlds = evolution_worlds(k_worlds, settings, env_cfg)  # (repeats, episodes)
    worlds = jax.tree.map(lambda x: jnp.broadcast_to(x[:, None], shape + x.shape[2:]), worlds)
    episode_keys = jax.vmap(lambda k: jax.random.split(k, shape[1] * shape[2]).reshape(shape[1:]))(k_episodes)
    return episode_keys, genomes, worlds


def objectives_from(fitness: jax.Array, episode_weight: jax.Array, population: pde.MaskedNetwork) -> jax.Array:
    """(repeats, pop, 2) objectives to minimise, (-mean fitness over the evaluation's episodes, hidden units), from
    the episodes' fitness (repeats, pop, episodes). A diverged episode makes its member's fitness NaN: worst."""
    weight = episode_weight[:, None, :]
    mean = jnp.sum(jnp.where(weight > 0, fitness, 0.0) * weight, -1) / jnp.sum(weight, -1)
    mean = jnp.where(jnp.any(jnp.isnan(fitness) & (weight > 0), -1), jnp.nan, mean)
    return jnp.stack([-mean, pde.hidden_units_used(population).astype(mean.dtype)], axis=-1)


class GenerationLog(NamedTuple):
    """A generation's log, (repeats,) leaves: the hypervolume and front size of the run's population, the evaluations
    made (step 3.1's and any the step made itself: PDE's acceptance "dominates") and which evaluated slots held
    members ((repeats, pop) bool: PDE's acceptance leaves a slot vacant); the last two from the algorithm's
    `log` (`pde.algorithm.StepLog`)."""

    hypervolume: jax.Array
    front_size: jax.Array
    evaluations: jax.Array
    members: jax.Array


class Episodes(NamedTuple):
    """A generation's step-3.1 episodes, (repeats, pop, episodes) leaves: what a child replays to be scored as
    its main parent was (PDE's trial_episodes "parents")."""

    keys: jax.Array
    worlds: object


def objectives(
    keys: jax.Array,
    model: mjx.Model,
    population: pde.MaskedNetwork,
    settings: RunSettings,
    env_cfg: EnvConfig,
    mesh=None,
) -> tuple[jax.Array, Episodes]:
    """Every repeat's population scored at once (paper step 3.1): one batched rollout, split across the mesh's
    devices if given; see `objectives_from`. Also returns the episodes it ran."""
    episode_keys, genomes, worlds = evaluation_batch(keys, population, settings, env_cfg)
    stats, _ = evaluate_with_keys(episode_keys, model, genomes, worlds, settings.model, env_cfg, mesh=mesh)
    return objectives_from(stats.fitness, settings.episode_weight, population), Episodes(episode_keys, worlds)


def trial_evaluator(model: mjx.Model, settings: RunSettings, episodes: Episodes, env_cfg: EnvConfig, mesh=None):
    """For ONE repeat (settings and episodes without the repeat axis): `pde.breeding.EvaluateFn`, its candidates (pop,)
    scored on the repeat's evolution worlds, each on the episodes of the member `episodes_of` names (-1: episodes
    of its own, from `key`). Its `rounds` scores R rounds' candidates in one rollout (`pde.breeding.scored_rounds`)."""
    shape = episodes.keys.shape  # (pop, episodes)

    def episode_keys(key: jax.Array, episodes_of: jax.Array) -> jax.Array:
        fresh = jax.random.key_data(jax.random.split(key, math.prod(shape)).reshape(shape))
        replayed = jax.random.key_data(episodes.keys)[jnp.maximum(episodes_of, 0)]
        own = (episodes_of < 0).reshape(shape[:1] + (1,) * (fresh.ndim - 1))
        return jax.random.wrap_key_data(jnp.where(own, fresh, replayed))

    def evaluate(key: jax.Array, candidates: pde.MaskedNetwork, episodes_of: jax.Array) -> jax.Array:
        genomes = jax.tree.map(lambda x: jnp.broadcast_to(x[:, None], shape + x.shape[1:]), candidates)
        keys = episode_keys(key, episodes_of)
        stats, _ = evaluate_with_keys(keys, model, genomes, episodes.worlds, settings.model, env_cfg, mesh=mesh)
        one = lambda x: x[None]  # noqa: E731  (objectives_from takes a repeat axis)
        return objectives_from(stats.fitness[None], settings.episode_weight[None], jax.tree.map(one, candidates))[0]

    def rounds(keys: jax.Array, candidates: pde.MaskedNetwork, episodes_of: jax.Array) -> jax.Array:
        """R rounds' candidates (R, pop) in one batch, each with its worlds broadcast to it, so that every leaf
        of the rollout is batched as the members are (`pde.breeding.scored_rounds`)."""
        batch = keys.shape + shape  # (R, pop, episodes)
        genomes = jax.tree.map(lambda x: jnp.broadcast_to(x[:, :, None], batch + x.shape[2:]), candidates)
        worlds = jax.tree.map(lambda x: jnp.broadcast_to(x, batch + x.shape[2:]), episodes.worlds)
        all_keys = jax.vmap(episode_keys)(keys, episodes_of)
        stats, _ = evaluate_with_keys(all_keys, model, genomes, worlds, settings.model, env_cfg, mesh=mesh)
        weight = jnp.broadcast_to(settings.episode_weight, keys.shape + settings.episode_weight.shape)
        return objectives_from(stats.fitness, weight, candidates)

    evaluate.rounds = rounds
    return evaluate


def advance(
    keys: jax.Array,
    e: Evolution,
    scores: jax.Array,
    settings: RunSettings,
    algorithm_name: str,
    num_hidden: int,
    evaluator=None,
    episodes: Episodes | None = None,
    rounds_per_call: int = 1,
) -> tuple[Evolution, GenerationLog]:
    """The algorithm's step for every repeat (PDE: steps 3.2-4.2) from the evaluated population's scores, and the
    generation's log. keys: (repeats,) the step's keys. evaluator(settings, episodes) -> `pde.breeding.EvaluateFn` for
    one repeat (`trial_evaluator`), given to a step that scores candidates itself (None: no such step), with
    rounds_per_call (static: `optimiser.refill_rounds_per_call`)."""
    algorithm = ALGORITHMS[algorithm_name].algorithm
    reference = hypervolume_reference(num_hidden)
    if evaluator is None:
        state, children, info = jax.vmap(algorithm.step)(keys, e.state, e.population, scores, settings.algorithm)
    else:

        def one(key, state, population, scores, settings, episodes):
            return algorithm.step(
                key,
                state,
                population,
                scores,
                settings.algorithm,
                evaluate=evaluator(settings, episodes),
                rounds_per_call=rounds_per_call,
            )

        state, children, info = jax.vmap(one)(keys, e.state, e.population, scores, settings, episodes)
    new = Evolution(e.key, children, e.population, scores, e.generation + 1, state)
    _, kept = run_population(new, algorithm)  # NSGA-II: its survivors
    front = jax.vmap(pde.nondominated_mask)(kept)
    volume = jax.vmap(lambda s, mask: pde.hypervolume(s, reference, mask))(kept, front)
    step_log = jax.vmap(algorithm.log)(info, scores)
    evaluations = scores.shape[1] + step_log.evaluations
    return new, GenerationLog(volume, jnp.sum(front, axis=-1), evaluations, step_log.members)


@functools.partial(jax.jit, static_argnums=1)  # one program, not an eager operation each
def run_population(e: Evolution, algorithm: Algorithm) -> tuple[pde.MaskedNetwork, jax.Array]:
    """Every repeat's population after its last generation, the members to test, with their objectives (the
    algorithm's `population_of`: the evaluated members for most; NSGA-II's survivors; PDE's with vacant slots
    NaN)."""
    return jax.vmap(algorithm.population_of)(e.state, e.evaluated, e.objectives)


def split_keys(e: Evolution) -> tuple[jax.Array, jax.Array, jax.Array]:
    """(next generation's, the evaluation's, the step's) keys, (repeats,) each."""
    return tuple(jnp.moveaxis(jax.vmap(lambda k: jax.random.split(k, 3))(e.key), 1, 0))


def init_population(key: jax.Array, cfg: ExperimentConfig) -> pde.MaskedNetwork:
    """Paper step 2.0 (weights N(0, 1), bits on with probability 0.5), repaired to min_hidden units on."""
    num_inputs, num_hidden = task_of(cfg.env).num_inputs, cfg.env.controller.num_hidden
    population = pde.init_population(key, cfg.optimiser.population, num_inputs, num_hidden, NUM_OUTPUTS)
    keys = jax.random.split(jax.random.fold_in(key, 1), cfg.optimiser.population)
    masks = jax.vmap(pde.repair_min_hidden, (0, 0, None))(keys, population.hidden_mask, cfg.optimiser.min_hidden)
    return population._replace(hidden_mask=masks)


def init_evolution(plan: RunPlan, params=None) -> Evolution:
    """Every repeat's random initial population (paper step 2.0), not yet evaluated. params: the algorithm's
    params of every repeat (`RunSettings.algorithm`), stacked from the plan's when not given."""
    cfg = plan.cfg
    keys = jnp.stack([jax.random.key(s) for s in plan.seeds])
    algorithm = algorithm_of(cfg).algorithm

    def one(key: jax.Array, params) -> Evolution:
        k_init, k_run = jax.random.split(key)
        state, population = algorithm.init(jax.random.fold_in(k_init, 2), init_population(k_init, cfg), params)
        nan = jnp.full((cfg.optimiser.population, 2), jnp.nan, jnp.float32)  # strongly typed: one compile
        return Evolution(k_run, population, population, nan, jnp.int32(0), state)

    return jax.jit(jax.vmap(one))(keys, algorithm_params(plan) if params is None else params)  # one program


def make_generation(cfg: ExperimentConfig):
    """The jitted generation of all repeats, (Evolution, RunSettings) -> (Evolution, GenerationLog): evaluate
    every member (step 3.1), then one step of the algorithm (PDE: 3.2-4.2) makes the next population. Compiled
    for the static part of the experiment only (the env's static part, the algorithm, the device count, and
    whether any run's step scores candidates itself, with how many refill rounds a rollout: `trial_rounds`), so one
    compiled function serves every generation and every setting of the traced values: a resumed run repeats the
    uninterrupted one exactly."""
    return _generation(static_part(cfg.env), cfg.optimiser.algorithm, cfg.devices, trial_rounds(cfg))


def trial_rounds(cfg: ExperimentConfig) -> int:
    """0 where no run of the experiment (no variant of a sweep) has a step that scores candidates of its own (PDE's
    acceptance "dominates"), else `optimiser.refill_rounds_per_call`: only then is that evaluation compiled into
    the generation, scoring that many rounds a rollout."""
    plan = run_plan(cfg)
    within = any(algorithm_of(v).algorithm.evaluates(p) for v, p in zip(plan.runs, plan.algorithm_params))
    return cfg.optimiser.refill_rounds_per_call if within else 0


def _generation_body(env_static: EnvConfig, algorithm_name: str, devices: int, trial_rounds: int):
    """One generation of all repeats, not jitted: (Evolution, RunSettings) -> (Evolution, GenerationLog).
    trial_rounds: `trial_rounds(cfg)`."""
    model, mesh = mjx_model(env_static), device_mesh(devices)
    num_hidden = env_static.controller.num_hidden
    evaluator = functools.partial(trial_evaluator, model, env_cfg=env_static, mesh=mesh) if trial_rounds else None

    def generation(e: Evolution, settings: RunSettings) -> tuple[Evolution, GenerationLog]:
        key, k_eval, k_step = split_keys(e)
        scores, episodes = objectives(k_eval, model, e.population, settings, env_static, mesh)
        new, history = advance(
            k_step, e, scores, settings, algorithm_name, num_hidden, evaluator, episodes, max(trial_rounds, 1)
        )
        return new._replace(key=key), history

    return generation


def _on_devices(call, devices: int):
    """`call(e, settings, *rest)` with the Evolution and RunSettings put on every device of the mesh first (the
    small PDE state lives on every device); `call` itself on one device."""
    mesh = device_mesh(devices)
    if mesh is None:
        return call
    replicated = NamedSharding(mesh, PartitionSpec())
    return lambda e, settings, *rest: call(*jax.device_put((e, settings), replicated), *rest)


@functools.lru_cache(maxsize=8)
def _generation(env_static: EnvConfig, algorithm_name: str, devices: int, trial_rounds: int):
    return _on_devices(jax.jit(_generation_body(env_static, algorithm_name, devices, trial_rounds)), devices)


def make_generations(cfg: ExperimentConfig):
    """`optimiser.generations_per_call` (k) generations in one device call, (Evolution, RunSettings, count) ->
    (Evolution, objectives, GenerationLog), the last two with a leading axis of k: generation i's evaluated
    objectives and log. Only the first `count` (<= k, traced) generations run; the rest leave the state as it is
    and their rows are to be dropped, so a last, shorter call reuses the compiled program. Why: each call costs a
    host round trip (launch, the loop's predicate, the log's fetch), which at the paper's batch is most of a
    generation's time on a GPU. k = 1 is `make_generation` itself, one call a generation."""
    k = cfg.optimiser.generations_per_call
    if k == 1:
        one = make_generation(cfg)

        def single(e: Evolution, settings: RunSettings, count: int = 1):
            e, history = one(e, settings)  # the log on the host (fetched anyway), so no more device calls
            return e, np.asarray(e.objectives)[None], jax.tree.map(lambda x: np.asarray(x)[None], history)

        return single
    return _generations(static_part(cfg.env), cfg.optimiser.algorithm, cfg.devices, k, trial_rounds(cfg))


@functools.lru_cache(maxsize=8)
def _generations(env_static: EnvConfig, algorithm_name: str, devices: int, k: int, trial_rounds: int):
    one = _generation_body(env_static, algorithm_name, devices, trial_rounds)

    @jax.jit
    def generations(e: Evolution, settings: RunSettings, count: jax.Array):
        def step(e: Evolution) -> tuple[Evolution, tuple[jax.Array, GenerationLog]]:
            e, history = one(e, settings)
            return e, (e.objectives, history)

        def skip(e: Evolution) -> tuple[Evolution, tuple[jax.Array, GenerationLog]]:
            shapes = jax.eval_shape(step, e)[1]
            return e, jax.tree.map(lambda s: jnp.zeros(s.shape, s.dtype), shapes)

        def body(e: Evolution, i: jax.Array):
            return jax.lax.cond(i < count, step, skip, e)

        e, (objectives, history) = jax.lax.scan(body, e, jnp.arange(k))
        return e, objectives, history

    placed = _on_devices(generations, devices)
    return lambda e, settings, count=k: placed(e, settings, jnp.int32(count))


def generation_of(evolution: Evolution) -> int:
    return int(np.asarray(evolution.generation).reshape(-1)[0])
