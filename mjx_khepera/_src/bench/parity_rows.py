"""Parity rows: noise off, the same episodes on MJX and the CPU version (paths on contact-free stretches, paired
statistics); noise on, the distributions of one throughput batch (mjx_khepera._src.cpu.agreement)."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
from mujoco import mjx

import pde
from mjx_khepera._src import cpu
from mjx_khepera._src.bench.setup import SHIFTS, STARTS, genomes, with_sim
from mjx_khepera._src.config import EnvConfig
from mjx_khepera._src.config.serialise import from_dict
from mjx_khepera._src.cpu import agreement
from mjx_khepera._src.episode.model_params import model_params
from mjx_khepera._src.sim.arena import World, make_world, stack_worlds


@dataclasses.dataclass(frozen=True)
class PairedParity:
    """Noise off: the same episodes on both backends, their paths and their statistics."""

    noise: bool
    episode_s: float
    trajectory: agreement.TrajectoryAgreement
    episodes: agreement.PairedAgreement


@dataclasses.dataclass(frozen=True)
class NoisyParity:
    """Noise on: one throughput batch's episodes on both backends, their distributions."""

    noise: bool
    batch: int
    episodes: agreement.Pair
    fitness_mean: agreement.Pair
    fitness_ks_d: float
    fitness_ks_p: float
    success_rate: agreement.Pair
    success_z_p: float


@dataclasses.dataclass(frozen=True)
class Parity:
    """The benchmark's parity section (none without the C twin: `--skip-cpu`)."""

    paired: PairedParity
    distribution: NoisyParity | None = None  # files written before it was measured lack it


def parity_json(parity: Parity | None) -> dict:
    """The benchmark JSON's `parity`: its fields in order ({} without one)."""
    return {} if parity is None else dataclasses.asdict(parity)


def parity_from_json(data: dict) -> Parity | None:
    """The benchmark JSON's `parity` ({}: none), typed and checked by the configs' own builder (`from_dict`)."""
    return from_dict(Parity, data, "parity") if data else None


def parity_worlds(cfg: EnvConfig) -> World:
    """Every start pose with three obstacle placements and with the obstacles parked: 30 worlds."""
    worlds = [make_world(cfg, start=s, obstacle_shift=shift) for shift in SHIFTS[:3] for s in STARTS]
    return stack_worlds(worlds + [make_world(cfg, start=s, obstacles=False) for s in STARTS] * 3)


def parity_genomes(key: jax.Array, batch: int, cfg: EnvConfig) -> pde.MaskedNetwork:
    """Random networks with outputs scaled up and half of them fully on, so that many drive into walls."""
    population = genomes(key, batch, cfg)
    return population._replace(w_out=population.w_out * 3.0, hidden_mask=population.hidden_mask.at[::2].set(True))


def parity_setup(cfg: EnvConfig):
    """The noise-off config, worlds and genomes of the paired comparison."""
    quiet = with_sim(cfg, noise=False)
    worlds = parity_worlds(quiet)
    return quiet, worlds, parity_genomes(jax.random.key(7), worlds.start_pose.shape[0], quiet)


def measure_parity(cfg: EnvConfig, sim: cpu.CpuSim, model: mjx.Model, compiled) -> PairedParity:
    """Noise off: the same 30 episodes on both backends, paths recorded every control step."""
    quiet, worlds, population = parity_setup(cfg)
    params = jax.tree.map(jnp.asarray, model_params(quiet))
    mjx_stats, mjx_path = jax.tree.map(np.asarray, compiled[0](jax.random.key(0), model, population, worlds, params))
    cpu_stats, cpu_path = cpu.evaluate(0, sim, population, worlds, model_params(quiet), quiet, record_every=1)
    return PairedParity(
        noise=False,
        episode_s=quiet.sim.episode_s,
        trajectory=agreement.trajectory_agreement(mjx_path, cpu_path, worlds, quiet),
        episodes=agreement.paired_agreement(mjx_stats, cpu_stats),
    )


def noisy_parity(stats: dict) -> NoisyParity | None:
    """Noise on: the MJX and CPU episodes of one throughput batch (same genomes and worlds, other draws)."""
    common = [b for b in (300, 3000, 30) if ("mjx", b) in stats and ("cpu", b) in stats]
    common = common or sorted(b for (kind, b) in stats if kind == "mjx" and ("cpu", b) in stats)
    if not common:
        return None
    batch = common[0]
    found = agreement.distribution_agreement(stats[("mjx", batch)], stats[("cpu", batch)])
    return NoisyParity(True, batch, **{f.name: getattr(found, f.name) for f in dataclasses.fields(found)})
