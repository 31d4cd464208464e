"""Shared fixtures: small configs and compiled models, built once per session (compiles are the cost on 2 cores)."""

from __future__ import annotations

import os
import shutil
import tempfile

import jax
import pytest

from mjx_khepera._src.cli import hooks
from mjx_khepera._src.cli.run import enable_compilation_cache
from mjx_khepera._src.config import ArenaConfig, EnvConfig, ObstacleConfig, RobotConfig, SimConfig, TaskConfig

# The robustness arena's two obstacles (configs/rf_localization.yaml uses the same).
TWO_OBSTACLES = (
    ObstacleConfig(center=(-0.1, -0.15), half_size=(0.12, 0.025)),
    ObstacleConfig(center=(0.2, -0.3), half_size=(0.025, 0.1)),
)

# The commands' compilation cache (mjx_khepera._src.cli.run.enable_compilation_cache) goes to a folder of this test
# session, shared by its workers (they inherit the environment) and removed at the end: tests leave ~/.cache alone.
# A folder the user names in MJX_KHEPERA_CACHE is used as given.
_OWN_CACHE = "MJX_KHEPERA_CACHE" not in os.environ
# Tests are compile-bound: at LLVM's lowest optimisation level the fast tier takes 2.6 min instead of 3.4 on 2 cores.
# Read when the backend starts (before any test computes); workers and the commands the tests start inherit it, so
# every run a test compares was made alike. Results agree with the default level to float rounding (a smoke run's
# genomes within 3e-6), not bit for bit; the commands keep XLA's default.
# The user's own flags are kept in the environment (this file is imported twice, and workers inherit it) for the
# notebooks' kernels, whose minutes are run time, not compiles.
USER_XLA_FLAGS_VAR = "MJX_KHEPERA_USER_XLA_FLAGS"
if USER_XLA_FLAGS_VAR not in os.environ:
    os.environ[USER_XLA_FLAGS_VAR] = os.environ.get("XLA_FLAGS", "")
    os.environ["XLA_FLAGS"] = f"{os.environ[USER_XLA_FLAGS_VAR]} --xla_backend_optimization_level=0".strip()
hooks.install()  # as the commands do: MuJoCo's warnings to stderr, MJX's Warp notice off stdout
if _OWN_CACHE:
    os.environ["MJX_KHEPERA_CACHE"] = tempfile.mkdtemp(prefix="mjx_khepera_test_cache_")
# The tests' own programs go there too: many files compile the same small rollout, and a worker that finds it there
# loads it instead of compiling it again.
enable_compilation_cache()


def pytest_unconfigure(config) -> None:
    if _OWN_CACHE and not hasattr(config, "workerinput"):  # the controller, once every worker is done
        shutil.rmtree(os.environ["MJX_KHEPERA_CACHE"], ignore_errors=True)


@pytest.fixture
def key() -> jax.Array:
    return jax.random.key(0)


def small_env(
    episode_s: float = 3.2, noise: bool = True, behaviour: str = "rf_localization", wall_contact: str = "stop"
) -> EnvConfig:
    return EnvConfig(
        robot=RobotConfig(wall_contact=wall_contact),
        arena=ArenaConfig(obstacles=TWO_OBSTACLES),
        sim=SimConfig(episode_s=episode_s, noise=noise),
        task=TaskConfig(behaviour=behaviour),
    ).validate()
