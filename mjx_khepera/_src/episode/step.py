"""The one control step, for numpy and JAX alike: every backend (the MJX rollout, `Environment.step`, the CPU version)
runs its episodes through these functions, so a new reading, fitness term or bookkeeping rule is written here once.

The shape is mujoco_playground's: a `State` holds the physics and what the robot senses now (`obs`, the network's
inputs), and a step returns the next State with the step's `reward` (the task's score: formula (1) or (2)'s
summand), `done` and `metrics` (the fitness terms, the wheels' encoders, whether the step ended within the success
radius). A backend brings only its physics and its noise: `drive(physics, action) -> (physics, encoders)` and
`sense(physics) -> Readings`. Its physics holds `pose` (..., 3), `step` (control steps taken) and `diverged`.

A step senses AFTER it moves (the readings of the state it leaves behind), so the reward of the next step reads
the readings its action was chosen from, as the paper's loop "sense, decide, drive, score" does.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import jax

from mjx_khepera._src.config import EnvConfig
from mjx_khepera._src.control.network import control
from mjx_khepera._src.episode.model_params import ModelParams
from mjx_khepera._src.sim.arena import World, schedule_index
from mjx_khepera._src.sim.env import Readings, time_s
from mjx_khepera._src.sim.kinematics import rolling_speeds
from mjx_khepera._src.sim.short_axis import sum_last
from mjx_khepera._src.tasks import StepTerms, task_of, terms
from pde.genome import MaskedNetwork


class Metrics(NamedTuple):
    """What one step measured beside its reward."""

    terms: StepTerms  # the fitness terms of formulas (1) and (2)
    encoders: Any  # (..., 2) the wheels' measured speeds over the step, fraction of the maximum
    inside: Any  # bool: the robot's centre ended the step within the success radius of the source (and live)
    live: Any  # bool: its world has not diverged


class State(NamedTuple):
    """One robot (or a batch) between two control steps."""

    physics: Any  # the backend's: `sim.env.EnvState` on MJX, the CPU version's arrays
    world: World  # the world it runs in (start, obstacles, the source's schedule)
    readings: Readings  # the sensors now
    obs: Any  # (..., num_inputs) the network's inputs now (the task's `observe` of the readings)
    reward: Any  # the last step's score (0 before the first)
    done: Any  # bool: diverged, or the episode's time is up
    metrics: Metrics  # the last step's (zeros before the first)


class Sums(NamedTuple):
    """An episode's running sums, over live steps (what `EpisodeStats` is made of)."""

    fitness: Any
    terms: StepTerms
    first_reach_s: Any  # (..., num_segments) float32: the first time within the success radius, NaN until then
    time_in_source_s: Any


class EpisodeStats(NamedTuple):
    """Per-episode results. Fitness is NaN where the world diverged: it can never be averaged in silently."""

    fitness: Any  # () mean per-step score of the configured behaviour (formula 1 or 2)
    terms: StepTerms  # episode means of each term
    first_reach_s: Any  # (num_segments,) first time (s) within success radius of each period's source; NaN
    time_in_source_s: Any  # () seconds spent within the success radius
    diverged: Any  # () bool
    final_pose: Any  # (3,)
    hidden_units: Any  # () int, formula (3)


def observed(xp: Any, physics: Any, world: World, readings: Readings, params: ModelParams, cfg: EnvConfig) -> State:
    """The State at `physics` sensing `readings`, before any step: reward and metrics zero, of the shapes a step
    gives them (computed by the step's own `score`, so a new term needs nothing here)."""
    still = xp.zeros(readings.ir.shape[:-1] + (2,), readings.ir.dtype)
    reward, metrics = score(xp, readings, still, still, still, physics, params, cfg)
    zero = lambda x: xp.zeros_like(x)  # noqa: E731
    obs = task_of(cfg).observe(xp, readings, params.world)
    return State(physics, world, readings, obs, zero(reward), physics.diverged, jax.tree.map(zero, metrics))


def score(
    xp: Any,
    readings: Readings,
    action: Any,
    encoders: Any,
    motion: Any,
    physics: Any,
    params: ModelParams,
    cfg: EnvConfig,
) -> tuple[Any, Metrics]:
    """A step's reward and metrics: the task's score of the readings taken before the move and the wheel speeds
    during it (commanded, measured, or implied by the body's motion), and whether the moved robot (`physics`) is
    within the success radius."""
    step_terms = terms.step_terms(
        xp, action, encoders, motion, readings.ir, readings.light, readings.rf_strength, params.world, params.task
    )
    live = ~physics.diverged
    distance2 = sum_last(xp, (physics.pose[..., :2] - readings.source) ** 2)
    inside = (distance2 <= params.task.success_radius**2) & live
    return task_of(cfg).score(xp, step_terms), Metrics(step_terms, encoders, inside, live)


def transition(
    xp: Any,
    drive: Callable[[Any, Any], tuple[Any, Any]],
    sense: Callable[[Any], Readings],
    state: State,
    action: Any,
    params: ModelParams,
    cfg: EnvConfig,
) -> State:
    """One control period: hold `action` (..., 2) (wheel commands in [-1, 1]) through `drive`, score the step,
    then `sense` the new physics."""
    physics, encoders = drive(state.physics, action)
    motion = rolling_speeds(xp, state.physics.pose, physics.pose, cfg.robot, cfg.sim.control_period)
    motion = motion / xp.asarray(params.world.max_wheel_speed)[..., None]
    reward, metrics = score(xp, state.readings, action, encoders, motion, physics, params, cfg)
    readings = sense(physics)
    obs = task_of(cfg).observe(xp, readings, params.world)
    done = physics.diverged | (xp.asarray(physics.step) >= cfg.sim.num_control_steps)
    return State(physics, state.world, readings, obs, reward, done, metrics)


def episode_step(
    xp: Any,
    drive: Callable[[Any, Any], tuple[Any, Any]],
    sense: Callable[[Any], Readings],
    state: State,
    sums: Sums,
    genome: MaskedNetwork,
    params: ModelParams,
    cfg: EnvConfig,
) -> tuple[State, Sums, Any]:
    """One control step of an episode, on every backend: the network decides from what the robot senses now, the
    backend drives and senses (`transition`), the episode's sums take the step (`accumulate`). Returns the next
    state, the sums and the command. Its stages are named scopes of a traced program, so that their kernels can be
    told apart (`bench.kernels`)."""
    with jax.named_scope("network"):
        command = control(xp, genome, state.obs, params.controller)
    after = transition(xp, drive, sense, state, command, params, cfg)
    with jax.named_scope("sums"):
        sums = accumulate(xp, sums, state, after, cfg)
    return after, sums, command


def no_sums(xp: Any, state: State) -> Sums:
    """An episode's sums before its first step (zeros; no source reached yet), of the state's shapes and types."""
    zero = lambda x: xp.zeros_like(x)  # noqa: E731
    segments = state.world.source_xy.shape[-2]
    nan = xp.full(state.reward.shape + (segments,), xp.nan, xp.float32)
    return Sums(zero(state.reward), jax.tree.map(zero, state.metrics.terms), nan, zero(state.reward))


def accumulate(xp: Any, sums: Sums, before: State, after: State, cfg: EnvConfig) -> Sums:
    """The sums after the step from `before` to `after`: reward and terms where live, the first reach in the period
    of the source schedule the step began in, the time spent inside."""
    live, inside = after.metrics.live, after.metrics.inside
    periods = sums.first_reach_s.shape[-1]
    segment = schedule_index(time_s(xp, before.physics.step, cfg), cfg.arena.source_period_s, periods, xp)
    reached = (xp.arange(periods) == xp.asarray(segment)[..., None]) & inside[..., None]
    first = xp.where(
        reached & xp.isnan(sums.first_reach_s), time_s(xp, after.physics.step, cfg)[..., None], sums.first_reach_s
    )
    return Sums(
        fitness=sums.fitness + xp.where(live, after.reward, 0.0),
        terms=jax.tree.map(lambda s, t: s + xp.where(live, t, 0.0), sums.terms, after.metrics.terms),
        first_reach_s=first,
        time_in_source_s=sums.time_in_source_s + xp.where(inside, cfg.sim.control_period, 0.0),
    )


def finish(xp: Any, sums: Sums, state: State, genome: MaskedNetwork, num_steps: int) -> EpisodeStats:
    """The episode's stats: means over its control steps, NaN fitness where the world diverged."""
    diverged = state.physics.diverged
    return EpisodeStats(
        fitness=xp.where(diverged, xp.nan, sums.fitness / num_steps),
        terms=jax.tree.map(lambda s: s / num_steps, sums.terms),
        first_reach_s=sums.first_reach_s,
        time_in_source_s=sums.time_in_source_s,
        diverged=diverged,
        final_pose=state.physics.pose,
        hidden_units=xp.sum(genome.hidden_mask, axis=-1),
    )
