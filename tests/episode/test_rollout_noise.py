"""The rollout draws each block of control steps' noise ahead of the block (`rollout.block_noise`): the same numbers
the step would draw one at a time (`control_step`, which `trace` runs), so every pose of an episode is the same, bit
for bit, whatever the block; and the kernel count sees the block's draws shared by its steps."""

from __future__ import annotations

import jax
import numpy as np
import pytest

from mjx_khepera._src.bench.kernels import control_step_kernels
from mjx_khepera._src.config import SimConfig, static_part
from mjx_khepera._src.episode.model_params import model_params
from mjx_khepera._src.episode.rollout import noise_block, rollout
from mjx_khepera._src.episode.trace import trace
from mjx_khepera._src.experiment import load_experiment
from mjx_khepera._src.sim.arena import make_world, mjx_model
from mjx_khepera._src.tasks import task_of
from pde.genome import init_population


def test_the_block_is_the_largest_divisor_of_the_episode_up_to_the_bound():
    sims = [SimConfig(episode_s=n * 0.032, noise_block=16) for n in (1875, 200, 100, 97, 4688)]
    assert [noise_block(s) for s in sims] == [15, 10, 10, 1, 16]
    assert noise_block(SimConfig(noise_block=1)) == 1 and noise_block(SimConfig(noise_block=4)) == 3
    for n in range(1, 200):
        sim = SimConfig(episode_s=n * 0.032, noise_block=16)
        assert sim.num_control_steps % noise_block(sim) == 0 and noise_block(sim) <= sim.noise_block


# 200 control steps (blocks of 10, or of 1: drawn inside the step), 97 (a prime: one step a block); noise on.
@pytest.mark.parametrize(("episode_s", "block"), [(6.4, 16), (3.104, 16), (6.4, 1)])
def test_every_pose_is_the_one_the_step_by_step_draws_give(episode_s: float, block: int):
    overrides = [f"env.sim.episode_s={episode_s}", f"env.sim.noise_block={block}"]
    cfg = load_experiment("configs/phototaxis.yaml", overrides).env
    genome = jax.tree.map(
        lambda x: x[0], init_population(jax.random.key(0), 1, task_of(cfg).num_inputs, cfg.controller.num_hidden, 2)
    )
    world, model, params, static = make_world(cfg), mjx_model(cfg), model_params(cfg), static_part(cfg)
    key = jax.random.key(7)
    _, path = jax.jit(lambda k: rollout(k, model, genome, world, params, static, record_every=1))(key)
    steps = jax.jit(lambda k: trace(k, model, genome, world, params, static))(key)
    assert path.shape[0] == cfg.sim.num_control_steps + 1
    np.testing.assert_array_equal(np.asarray(path[:-1]), np.asarray(steps.pose))
    assert np.ptp(np.asarray(steps.pose[:, 0])) > 0.01  # the robot moved: the draws mattered


def test_the_kernel_count_shares_a_blocks_draws_among_its_steps():
    overrides = ["env.sim.episode_s=3.2", "env.sim.noise_block=16"]  # 100 steps: 10 blocks of 10
    cfg = load_experiment("configs/phototaxis.yaml", overrides).env
    found = control_step_kernels(cfg, 4)
    assert found["block"] == 10 and found["every_step"] > 0 and found["per_block"] > 0
    assert found["kernels"] == pytest.approx(found["every_step"] + found["per_block"] / 10, abs=0.1)
    assert "noise" not in found["by_stage"] or found["by_stage"]["noise"] < 1  # no draw left in the step itself
