"""The baselines plug into the same jitted generation as PDE-EMO, and their state survives a checkpoint."""

from __future__ import annotations

import importlib.util

import jax
import numpy as np
import pytest

from mjx_khepera._src.evolution import checkpoint
from mjx_khepera._src.evolution import generation as evolve
from mjx_khepera._src.evolution.settings import run_plan, run_settings
from mjx_khepera._src.experiment import load_experiment

TINY = ["env.sim.episode_s=1.28", "optimiser.population=8", "optimiser.repeats=2"]


def _evosax(name: str):
    """An evosax baseline: run where the evosax extra is installed (CI installs it with dev)."""
    missing = importlib.util.find_spec("evosax") is None
    return pytest.param(name, marks=[pytest.mark.slow, pytest.mark.skipif(missing, reason="no evosax")])


@pytest.mark.parametrize(
    "algorithm", ["es", pytest.param("weighted_de", marks=pytest.mark.slow), _evosax("evosax_cma_es")]
)
def test_baseline_generation_and_checkpoint_round_trip(algorithm, tmp_path):
    cfg = load_experiment("configs/smoke.yaml", TINY + [f"optimiser.algorithm={algorithm}"])
    generation, settings = evolve.make_generation(cfg), run_settings(run_plan(cfg))
    evolution, history = generation(evolve.init_evolution(run_plan(cfg)), settings)
    assert np.all(np.isfinite(np.asarray(evolution.objectives)))
    hidden = np.asarray(evolution.objectives[..., 1])
    if algorithm != "weighted_de":  # no structural search: every hidden unit on
        assert np.all(hidden == cfg.env.controller.num_hidden)
    checkpoint.save_checkpoint(tmp_path / "c.npz", evolution, [], cfg)
    loaded, _ = checkpoint.load_checkpoint(tmp_path / "c.npz", cfg)
    plain = lambda x: jax.random.key_data(x) if jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key) else x
    for a, b in zip(jax.tree.leaves(evolution), jax.tree.leaves(loaded)):
        np.testing.assert_array_equal(np.asarray(plain(a)), np.asarray(plain(b)))
    again, _ = generation(loaded, settings)
    np.testing.assert_array_equal(
        np.asarray(again.objectives), np.asarray(generation(evolution, settings)[0].objectives)
    )


ALONE = [
    "optimiser.crossover_rate=0.9",
    "optimiser.mutation_rate=0.05",
    "env.sensors.light_intensity=0.1",
    "env.controller.hidden_activation=tanh",
    "env.task.speed_reading=encoders",
]


@pytest.mark.slow
def test_a_sweep_variant_equals_its_own_run():
    """Variants ride along the repeat axis, optimiser tunables and model settings alike: the second variant's
    repeats are exactly its stand-alone run, and one compiled generation serves both."""
    second = "{" + ", ".join(f"{k.replace('=', ': ')}" for k in ALONE) + "}"
    swept_cfg = load_experiment("configs/smoke.yaml", TINY + [f"sweep=[{{optimiser.crossover_rate: 0.3}}, {second}]"])
    alone_cfg = load_experiment("configs/smoke.yaml", TINY + ALONE)
    assert run_plan(swept_cfg).seeds == (0, 1, 0, 1)
    assert evolve.make_generation(swept_cfg) is evolve.make_generation(alone_cfg)  # traced: the same program
    swept, alone = evolve.init_evolution(run_plan(swept_cfg)), evolve.init_evolution(run_plan(alone_cfg))
    for _ in range(2):
        swept, _ = evolve.make_generation(swept_cfg)(swept, run_settings(run_plan(swept_cfg)))
        alone, _ = evolve.make_generation(alone_cfg)(alone, run_settings(run_plan(alone_cfg)))
    np.testing.assert_allclose(np.asarray(swept.objectives[2:]), np.asarray(alone.objectives), rtol=1e-5, atol=1e-6)
    np.testing.assert_array_equal(
        np.asarray(swept.population.hidden_mask[2:]), np.asarray(alone.population.hidden_mask)
    )
    assert not np.array_equal(np.asarray(swept.population.w_in[:2]), np.asarray(swept.population.w_in[2:]))


def test_sweep_rejects_keys_that_would_recompile():
    from mjx_khepera._src.config import ConfigError

    with pytest.raises(ConfigError, match=r"sweep\[0\].*env.sim.episode_s"):
        load_experiment("configs/smoke.yaml", ["sweep=[{env.sim.episode_s: 3.2}]"])
    with pytest.raises(ConfigError, match=r"sweep\[1\].*env.controller.hidden_activation"):
        load_experiment("configs/smoke.yaml", ["sweep=[{seed: 1}, {env.controller.hidden_activation: relu}]"])
