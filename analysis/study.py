"""What the studies share: a finished run's tested controllers, and its world with longer episodes."""

from __future__ import annotations

import argparse
from pathlib import Path

import jax
import jax.numpy as jnp

import mjx_khepera
from mjx_khepera._src.config import to_dict
from mjx_khepera._src.experiment import load_experiment
from mjx_khepera._src.experiment.assess import Controllers
from mjx_khepera._src.experiment.retest import load_controllers


def parser(doc: str) -> argparse.ArgumentParser:
    """The flags every study takes: the run's folder and the episode length."""
    p = argparse.ArgumentParser(description=doc, formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("run", type=Path, help="a finished run's folder (config.json, genomes.npz)")
    p.add_argument("--episode-s", type=float, default=120.0, help="episode length (s), beyond the tables' 60 s")
    return p


def run_world(run: Path, episode_s: float) -> tuple[mjx_khepera.Environment, Controllers]:
    """The run's own world (every env setting of its config.json) with `episode_s` episodes, and the controllers it
    tested (its `evaluation.test_controllers`)."""
    cfg = load_experiment(run / "config.json")
    settings = _flat(to_dict(cfg.env)) | {"sim__episode_s": episode_s}
    env = mjx_khepera.make(cfg.env.task.behaviour, **settings)
    return env, load_controllers(run / "genomes.npz", cfg.evaluation.test_controllers)


def _flat(tree: dict, prefix: str = "") -> dict:
    """{"sim": {"noise": True}} -> {"sim__noise": True}: `make`'s override keys."""
    out = {}
    for key, value in tree.items():
        out |= _flat(value, f"{prefix}{key}__") if isinstance(value, dict) else {f"{prefix}{key}": value}
    return out


def repeated(controllers: Controllers, trials: int, keep: jax.Array | None = None):
    """The controllers' genomes `trials` times over a new leading axis: leaves (trials, K, ...)."""
    genomes = controllers.genomes if keep is None else jax.tree.map(lambda x: x[keep], controllers.genomes)
    return jax.tree.map(lambda x: jnp.repeat(x[None], trials, 0), genomes)


def samples_within(seconds: float, record_every: int, control_period_s: float) -> int:
    """The index of the last pose recorded within `seconds` (pose i is at i x record_every control periods)."""
    return int(seconds / (record_every * control_period_s))
