"""How far the CPU version and the MJX rollout agree: paths on contact-free stretches, and episode statistics.

MJX runs in float32, MuJoCo C in float64, and contacts amplify any difference, so paths are compared tightly only
before a robot first comes near a wall or obstacle (benchmarks/NOTES.md, Parity); whole episodes are compared through
their fitness and success statistics. With noise off the pairs are the same episode and are compared pair by pair;
with noise on the draws differ, so only the distributions are comparable (two-sample Kolmogorov-Smirnov on the
fitness, a two-proportion z-test on the success rate).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from mjx_khepera._src.config import EnvConfig
from mjx_khepera._src.episode.rollout import EpisodeStats
from mjx_khepera._src.sim.arena import World, path_clearance

# m: a pose within body radius + this of a box counts as (about to be) in contact; more than one physics step at
# full speed (2.6 mm), since walls that stop the robot leave it up to a step short of touching.
CONTACT_MARGIN = 3e-3


@dataclasses.dataclass(frozen=True)
class Pair:
    """One figure on each backend."""

    mjx: float
    cpu: float


@dataclasses.dataclass(frozen=True)
class TrajectoryAgreement:
    """Paired paths: their largest differences before the first near-contact, and over whole paths."""

    episodes: int
    poses_compared: int
    episodes_with_contact: int
    contact_free_max_position_m: float
    contact_free_max_heading_rad: float
    whole_max_position_m: float
    whole_median_final_position_m: float


@dataclasses.dataclass(frozen=True)
class PairedAgreement:
    """The same episodes (noise off) pair by pair."""

    episodes: int
    fitness_max_abs_diff: float
    fitness_median_abs_diff: float
    fitness_mean: Pair
    success_rate: Pair
    success_agreement: float
    first_reach_max_abs_diff_s: float
    time_in_source_max_abs_diff_s: float
    diverged: Pair


@dataclasses.dataclass(frozen=True)
class DistributionAgreement:
    """Episodes with noise on (other draws): their distributions, by a KS test and a two-proportion z-test."""

    episodes: Pair
    fitness_mean: Pair
    fitness_ks_d: float
    fitness_ks_p: float
    success_rate: Pair
    success_z_p: float


def contact_free_length(trajectory: np.ndarray, worlds: World, cfg: EnvConfig) -> np.ndarray:
    """(B,) how many leading poses of each trajectory (B, T, 3) come before its first near-contact."""
    obstacle_xy = np.asarray(worlds.obstacle_xy).reshape((trajectory.shape[0],) + np.shape(worlds.obstacle_xy)[-2:])
    gaps = path_clearance(trajectory[..., :2], np.asarray(obstacle_xy, np.float64), cfg.arena)
    near = gaps < cfg.robot.body_radius + CONTACT_MARGIN
    return np.where(near.any(-1), near.argmax(-1), near.shape[-1])


def trajectory_agreement(mjx_path, cpu_path, worlds: World, cfg: EnvConfig) -> TrajectoryAgreement:
    """Largest position (m) and heading (rad) differences over the contact-free prefixes of paired trajectories
    (..., T, 3), and over whole trajectories for information."""
    a, b = (np.asarray(p, np.float64).reshape(-1, *np.shape(p)[-2:]) for p in (mjx_path, cpu_path))
    length = np.minimum(contact_free_length(a, worlds, cfg), contact_free_length(b, worlds, cfg))
    prefix = np.arange(a.shape[1]) < length[:, None]
    position = np.linalg.norm(a[..., :2] - b[..., :2], axis=-1)
    heading = np.abs(a[..., 2] - b[..., 2])
    return TrajectoryAgreement(
        episodes=int(a.shape[0]),
        poses_compared=int(prefix.sum()),
        episodes_with_contact=int(np.sum(length < a.shape[1])),
        contact_free_max_position_m=float(np.max(position, where=prefix, initial=0.0)),
        contact_free_max_heading_rad=float(np.max(heading, where=prefix, initial=0.0)),
        whole_max_position_m=float(np.max(position)),
        whole_median_final_position_m=float(np.median(position[:, -1])),
    )


def _reached(stats: EpisodeStats) -> np.ndarray:
    """(B, S) whether each episode reached the source in each segment of its schedule."""
    first = np.asarray(stats.first_reach_s, np.float64)
    return np.isfinite(first).reshape(-1, first.shape[-1])


def paired_agreement(mjx_stats: EpisodeStats, cpu_stats: EpisodeStats) -> PairedAgreement:
    """The same episodes (noise off) compared pair by pair: fitness differences, success agreement (every
    segment of the source schedule) and the difference of the first-reach times where both succeeded."""
    fa, fb = (np.asarray(s.fitness, np.float64).ravel() for s in (mjx_stats, cpu_stats))
    sa, sb = _reached(mjx_stats), _reached(cpu_stats)
    ra, rb = (np.asarray(s.first_reach_s, np.float64).reshape(sa.shape) for s in (mjx_stats, cpu_stats))
    both = sa & sb
    difference = np.abs(fa - fb)
    finite = np.isfinite(difference).any()
    return PairedAgreement(
        episodes=int(fa.size),
        fitness_max_abs_diff=float(np.nanmax(difference)) if finite else math.nan,
        fitness_median_abs_diff=float(np.nanmedian(difference)) if finite else math.nan,
        fitness_mean=Pair(float(np.nanmean(fa)), float(np.nanmean(fb))),
        success_rate=Pair(float(sa.mean()), float(sb.mean())),
        success_agreement=float(np.mean(sa == sb)),
        first_reach_max_abs_diff_s=float(np.max(np.abs(ra - rb)[both])) if both.any() else 0.0,
        time_in_source_max_abs_diff_s=float(
            np.max(np.abs(np.subtract(mjx_stats.time_in_source_s, cpu_stats.time_in_source_s)))
        ),
        diverged=Pair(int(np.sum(mjx_stats.diverged)), int(np.sum(cpu_stats.diverged))),
    )


def ks_two_sample(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """Two-sample Kolmogorov-Smirnov statistic D and its asymptotic p-value (Stephens' small-sample correction)."""
    a, b = np.sort(a), np.sort(b)
    grid = np.concatenate([a, b])
    d = float(np.max(np.abs(np.searchsorted(a, grid, "right") / a.size - np.searchsorted(b, grid, "right") / b.size)))
    n = a.size * b.size / (a.size + b.size)
    lam = (math.sqrt(n) + 0.12 + 0.11 / math.sqrt(n)) * d
    p = 2 * sum((-1) ** (k - 1) * math.exp(-2 * k * k * lam * lam) for k in range(1, 101))
    return d, float(min(max(p, 0.0), 1.0)) if d > 0 else 1.0


def distribution_agreement(mjx_stats: EpisodeStats, cpu_stats: EpisodeStats) -> DistributionAgreement:
    """Episodes with noise on (different draws): KS test on the finite fitness values, two-proportion z-test on
    the success rate (per episode and schedule segment). Large p-values mean no detectable difference."""
    fa, fb = (np.asarray(s.fitness, np.float64).ravel() for s in (mjx_stats, cpu_stats))
    fa, fb = fa[np.isfinite(fa)], fb[np.isfinite(fb)]
    d, p = ks_two_sample(fa, fb)
    sa, sb = _reached(mjx_stats).ravel(), _reached(cpu_stats).ravel()
    pooled = (sa.sum() + sb.sum()) / (sa.size + sb.size)
    se = math.sqrt(max(pooled * (1 - pooled) * (1 / sa.size + 1 / sb.size), 1e-300))
    z = (sa.mean() - sb.mean()) / se if 0 < pooled < 1 else 0.0
    return DistributionAgreement(
        episodes=Pair(int(sa.size), int(sb.size)),
        fitness_mean=Pair(float(fa.mean()), float(fb.mean())),
        fitness_ks_d=d,
        fitness_ks_p=p,
        success_rate=Pair(float(sa.mean()), float(sb.mean())),
        success_z_p=float(math.erfc(abs(z) / math.sqrt(2))),
    )
