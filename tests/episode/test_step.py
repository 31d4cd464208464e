"""The one control step (`episode.step`): every backend runs it, so what is written there once reaches them all.

A new fitness term is one field and one line of `tasks.terms.step_terms`; patched in there, it reaches the MJX
rollout and the CPU version (MuJoCo C), which agree on it. A robot stepped by hand through `Environment.reset` and
`Environment.step` (mujoco_playground's State: obs, reward, done, metrics) scores as its episode in `evaluate`.
"""

from __future__ import annotations

import functools
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from mujoco import mjx

import mjx_khepera
from mjx_khepera._src import cpu
from mjx_khepera._src.config import static_part
from mjx_khepera._src.episode import rollout
from mjx_khepera._src.episode.model_params import model_params
from mjx_khepera._src.sim.arena import compile_model, make_world, stack_worlds
from mjx_khepera._src.tasks import StepTerms, task_of, terms
from pde.genome import init_population
from tests.conftest import small_env


class TermsAndTurn(NamedTuple("TermsAndTurn", [(name, Any) for name in (*StepTerms._fields, "turn")])):
    """The paper's terms and a new one: how hard the step turns (|w_L - w_R|, unclipped)."""


def with_turn(original):
    @functools.wraps(original)
    def step_terms(xp, command, *rest):
        return TermsAndTurn(*original(xp, command, *rest), xp.abs(command[..., 0] - command[..., 1]))

    return step_terms


@pytest.mark.slow
def test_a_new_term_written_once_reaches_the_mjx_rollout_and_the_cpu_version(monkeypatch):
    monkeypatch.setattr(terms, "step_terms", with_turn(terms.step_terms))
    cfg = small_env(episode_s=0.64, noise=False)  # 10 control steps; noise off: the same episodes on both
    worlds = stack_worlds([make_world(cfg, start=s, obstacles=False) for s in ("TL", "CO", "BR")])
    genomes = init_population(jax.random.key(1), 3, task_of(cfg).num_inputs, cfg.controller.num_hidden, 2)
    params = model_params(cfg)
    evaluate = jax.jit(functools.partial(rollout.evaluate, cfg=static_part(cfg)))  # traced with the patch in
    on_mjx, _ = evaluate(jax.random.key(0), mjx.put_model(compile_model(cfg)), genomes, worlds, params)
    sim = cpu.make_sim(cfg, nthread=1, mode="threads")  # in this process, where the patch is
    try:
        on_cpu, _ = cpu.evaluate(0, sim, genomes, worlds, params, cfg)
    finally:
        cpu.close_sim(sim)
    assert type(on_mjx.terms) is TermsAndTurn and type(on_cpu.terms) is TermsAndTurn
    assert np.all(np.asarray(on_mjx.terms.turn) > 0)  # random networks turn
    np.testing.assert_allclose(on_cpu.terms.turn, on_mjx.terms.turn, rtol=1e-4)


@pytest.mark.slow
def test_a_robot_stepped_by_hand_scores_as_its_episode_in_evaluate():
    env = mjx_khepera.make("rf_localization", sim__episode_s=0.64, sim__noise=False)  # noise off: keys play no part
    genome = jax.tree.map(lambda x: x[0], env.init_population(jax.random.key(2), 1))
    state, rewards = env.reset(jax.random.key(0)), []
    assert state.obs.shape == (env.task.num_inputs,) and not state.done
    for i in range(env.cfg.sim.num_control_steps):
        state = env.step(jax.random.key(i), state, env.act(genome, state.obs))
        np.testing.assert_allclose(state.reward, env.task.score(jnp, state.metrics.terms), rtol=1e-6)  # the score
        rewards.append(float(state.reward))
    assert bool(state.done)  # the episode's time is up
    stats, _ = env.evaluate(jax.random.key(5), jax.tree.map(lambda x: x[None], genome))
    np.testing.assert_allclose(np.mean(rewards), stats.fitness[0], rtol=1e-5)
    np.testing.assert_allclose(state.physics.pose, stats.final_pose[0], atol=1e-5)


@pytest.mark.parametrize(
    ("heading", "motion_speed"),
    [(np.pi / 2, 0.0), (np.pi / 4, 0.5), (-np.pi / 2, 1.0)],
    ids=["into the wall", "glancing off it", "away from it"],
)
def test_the_motion_reading_scores_only_the_move_a_wall_lets_through(heading, motion_speed):
    """A robot at the north wall driven at full speed: the command reads V = 1 whatever the wall does; the motion
    reading reads the move projected on the heading, nothing while it pushes straight in, cos^2 45 degrees = 0.5
    while it glides along the wall at 45 degrees, all of it driving away."""
    speeds = {}
    for reading in ("command", "motion"):
        env = mjx_khepera.make("phototaxis", sim__episode_s=0.64, sim__noise=False, task__speed_reading=reading)
        state = env.reset(jax.random.key(0), env.world(start="CO"))
        y = 0.5 - env.cfg.robot.body_radius  # touching the wall's inner face
        data = state.physics.data.replace(qpos=jnp.array([0.0, y, heading]))
        state = state._replace(physics=state.physics._replace(data=data))
        for i in range(3):
            state = env.step(jax.random.key(i), state, jnp.ones(2))
        speeds[reading] = float(state.metrics.terms.speed)
    assert speeds["command"] == pytest.approx(1.0)
    assert speeds["motion"] == pytest.approx(motion_speed, abs=0.02)
