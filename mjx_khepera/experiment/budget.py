"""What an experiment asks of the device, checked before anything is compiled: enough devices, and memory for a
generation's batch."""

from __future__ import annotations

import os

import jax

from mjx_khepera.config import ConfigError, ExperimentConfig
from mjx_khepera.evolution.settings import num_episodes, run_seeds

# Measured: the compiled generation's temporaries on the CPU, 7.3-7.9 kB per episode at 60-240 episodes
# (memory_analysis of evolution.generation); doubled for margin and the tests' batches.
BYTES_PER_EPISODE = 16_000
MEMORY_SHARE = 0.8  # of the device's memory a run may plan to use


def check_budget(cfg: ExperimentConfig) -> None:
    """ConfigError if the devices asked for are not there, or a generation would not fit their memory."""
    available = jax.device_count()
    if cfg.devices > available:
        raise ConfigError(f"--devices / config.devices: {cfg.devices} asked for, {available} available")
    episodes = len(run_seeds(cfg)) * cfg.optimiser.population * num_episodes(cfg)
    need, have = episodes * BYTES_PER_EPISODE, device_memory() * (cfg.devices or available)
    if need > MEMORY_SHARE * have:
        raise ConfigError(
            f"a generation's {episodes:,} episodes need about {need / 1e9:.1f} GB, more than the "
            f"{have / 1e9:.1f} GB of the device(s); shrink optimiser.population, optimiser.repeats, "
            "optimiser.episodes_per_evaluation or the sweep"
        )


def device_memory() -> float:
    """Bytes of the first device's memory (the host's for the CPU)."""
    stats = jax.devices()[0].memory_stats() or {}
    if "bytes_limit" in stats:
        return float(stats["bytes_limit"])
    return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
