"""The public API as a researcher meets it (`mjx_khepera.make`, `Environment.evaluate`, `register_task`,
`register_algorithm`): a registered task runs by name with the score it was given, a registered algorithm's params
come from its own defaults, and the package's names are plain attributes."""

from __future__ import annotations

from typing import NamedTuple

import jax
import numpy as np
import pytest

import mjx_khepera
from mjx_khepera._src.config import ConfigError
from mjx_khepera._src.evolution.settings import run_plan, run_settings
from mjx_khepera._src.experiment import load_experiment
from pde.algorithm import Algorithm


@pytest.fixture
def registered():
    """Names registered by a test, removed after it so other tests see only the built-ins."""
    names = []
    yield names
    for registry, name in names:
        registry.pop(name, None)


def constant_task(name: str) -> mjx_khepera.Task:
    """Phototaxis' inputs, and a step score of exactly 1: every episode's fitness (the mean) is 1."""
    photo = mjx_khepera.TASKS["phototaxis"]
    return mjx_khepera.Task(
        name=name,
        num_inputs=photo.num_inputs,
        observe=photo.observe,
        score=lambda xp, terms: xp.ones_like(terms.speed),
        default_success_radius=photo.default_success_radius,
        default_env=photo.default_env,
    )


def test_a_registered_task_runs_by_name_with_its_own_score(registered, key):
    mjx_khepera.register_task(constant_task("constant"))
    registered.append((mjx_khepera.TASKS, "constant"))
    env = mjx_khepera.make("constant", sim__episode_s=0.64)
    assert env.task.name == "constant" and env.cfg.task.behaviour == "constant"
    genomes = env.init_population(jax.random.key(1), 3)
    stats, _ = env.evaluate(key, genomes)
    assert stats.fitness.shape == (3,)
    np.testing.assert_allclose(np.asarray(stats.fitness), 1.0, rtol=1e-6)  # the mean of a score of 1
    again, _ = env.evaluate(key, genomes)  # the same key: the same episodes
    np.testing.assert_array_equal(np.asarray(again.final_pose), np.asarray(stats.final_pose))
    with pytest.raises(ValueError, match="registered already"):
        mjx_khepera.register_task(constant_task("constant"))


class HoldParams(NamedTuple):
    sigma: float = 0.1  # unused by the step: a param to check and sweep
    keep: int = 1


def hold_init(key, population, params):
    return (), population


def hold_step(key, state, population, objectives, params):
    """The population unchanged: the smallest `Algorithm` there is (its info: nothing)."""
    return state, population, ()


def test_a_registered_algorithm_is_configured_from_its_own_defaults(registered):
    entry = mjx_khepera.AlgorithmEntry(
        "hold", Algorithm(hold_init, hold_step, HoldParams), "hold (a test)", bounds={"sigma": "positive"}
    )
    mjx_khepera.register_algorithm(entry)
    registered.append((mjx_khepera.ALGORITHMS, "hold"))
    tiny = ["optimiser.algorithm=hold", "optimiser.repeats=2", "env.sim.episode_s=0.64"]
    cfg = load_experiment("configs/smoke.yaml", tiny + ["optimiser.params.sigma=3"])
    assert cfg.optimiser.params == {"sigma": 3.0, "keep": 1}  # every param spelled out, as config.json keeps it
    np.testing.assert_array_equal(np.asarray(run_settings(run_plan(cfg)).algorithm.sigma), [3.0, 3.0])  # one per repeat
    assert load_experiment("configs/smoke.yaml", tiny + ["sweep=[{optimiser.params.keep: 2}]"]).sweep  # sweepable
    for bad, words in [("optimiser.params.rate=1", ["'rate'", "not a param of hold", "sigma"]),
                       ("optimiser.params.sigma=0", ["optimiser.params.sigma", "positive"]),
                       ("optimiser.params.keep=0.5", ["optimiser.params.keep", "int"])]:  # fmt: skip
        with pytest.raises(ConfigError) as error:
            load_experiment("configs/smoke.yaml", tiny + [bad])
        assert all(word in str(error.value) for word in words), str(error.value)


def test_the_public_names_are_plain_attributes():
    for name in mjx_khepera.__all__:
        assert getattr(mjx_khepera, name) is not None, name
    assert mjx_khepera.register_task == mjx_khepera.TASKS.register
    assert mjx_khepera.register_algorithm == mjx_khepera.ALGORITHMS.register


def test_the_api_turns_on_the_commands_compilation_cache(tmp_path, monkeypatch):
    """`enable_compilation_cache` (as `run_experiment` calls it by default) puts the cache in the commands' folder."""
    monkeypatch.setenv("MJX_KHEPERA_CACHE", str(tmp_path / "cache"))
    names = ("jax_compilation_cache_dir", "jax_persistent_cache_min_compile_time_secs")
    before = {name: getattr(jax.config, name) for name in names}
    try:
        assert mjx_khepera.enable_compilation_cache() == str(tmp_path / "cache")
        assert jax.config.jax_compilation_cache_dir == str(tmp_path / "cache")
    finally:
        for name, value in before.items():
            jax.config.update(name, value)
