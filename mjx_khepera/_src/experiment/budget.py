"""What an experiment asks of the device, checked before anything is compiled: enough devices, and memory for a
generation's batch."""

from __future__ import annotations

import os

import jax

from mjx_khepera._src.config import ConfigError, ExperimentConfig
from mjx_khepera._src.evolution.settings import RunPlan

# Measured: the compiled generation's temporaries on the CPU, 7.3-7.9 kB per episode at 60-240 episodes
# (memory_analysis of evolution.generation); doubled for margin and the tests' batches.
BYTES_PER_EPISODE = 16_000
MEMORY_SHARE = 0.8  # of the device's memory a run may plan to use


def check_budget(plan: RunPlan) -> None:
    """ConfigError if the devices asked for are not there, or a generation would not fit their memory."""
    cfg, available = plan.cfg, jax.device_count()
    if cfg.devices > available:
        raise ConfigError(f"--devices / config.devices: {cfg.devices} asked for, {available} available")
    members = len(plan.seeds) * cfg.optimiser.population
    have = device_memory() * (cfg.devices or available)
    batches = (
        ("a generation's", members * plan.episodes, "optimiser.episodes_per_evaluation"),
        ("the tests'", members * episodes_tested(cfg), "evaluation.test_trials, evaluation.robustness_trials"),
    )
    for what, episodes, knobs in batches:
        need = episodes * BYTES_PER_EPISODE
        if need > MEMORY_SHARE * have:
            raise ConfigError(
                f"{what} {episodes:,} episodes need about {need / 1e9:.1f} GB, more than the {have / 1e9:.1f} GB of "
                f"the device(s); shrink optimiser.population, optimiser.repeats, {knobs} or the sweep"
            )


def episodes_tested(cfg: ExperimentConfig) -> int:
    """Episodes per member in the tests' larger program: the evolution world's and Tables 6-7's (the moving
    source's program has fewer)."""
    ev = cfg.evaluation
    worlds = (len(ev.start_positions) if "start_positions" in ev.robustness else 0) + (
        5 if "obstacles" in ev.robustness and cfg.env.arena.obstacles else 0
    )
    return ev.test_trials + ev.robustness_trials * worlds


def device_memory() -> float:
    """Bytes of the first device's memory (the host's for the CPU)."""
    stats = jax.devices()[0].memory_stats() or {}
    if "bytes_limit" in stats:
        return float(stats["bytes_limit"])
    return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
