"""The rollout's program at the paper's batch, to compare two versions of the step's code on one device: for each
paper experiment, the control step's kernels (batch 300), the evaluator's trace and cold compile, one rollout's
time (1 500 episodes of 60 s; the median of three after the first) and a digest of every episode's stats. Run it
from each version's tree on the same machine; equal digests mean the same numbers, bit for bit. Prints one line
an experiment and writes OUT.json, and OUT.npz with the stats themselves.

    python benchmarks/step_program.py TAG OUT [--quick] [--without-collision]

--quick: batch 16, 0.64 s episodes (a check of the script). --without-collision: the move is never checked against
the walls (MuJoCo's collision skipped; robots pass through walls and the stats mean nothing), to time the rest of
the step: what the collision costs is the difference.
"""

from __future__ import annotations

import hashlib
import json
import statistics
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

from mjx_khepera._src.bench import setup
from mjx_khepera._src.bench.kernels import control_step_kernels
from mjx_khepera._src.config import static_part
from mjx_khepera._src.episode.model_params import model_params
from mjx_khepera._src.episode.rollout import _evaluator
from mjx_khepera._src.experiment import load_experiment
from mjx_khepera._src.sim import env
from mjx_khepera._src.sim.arena import make_world, mjx_model

EPISODES = 1500  # the paper's batch: 10 repeats x 30 members x 5 episodes
KERNEL_BATCH = 300


def rollout_inputs(name: str, batch: int, quick: bool):
    """(env config, the evaluator's arguments): a paper experiment's rollout of `batch` episodes of its world (0.64 s
    episodes where quick), random networks as generation 0's."""
    cfg = load_experiment(f"configs/{name}.yaml", ["env.sim.episode_s=0.64"] if quick else []).env
    genomes = setup.genomes(jax.random.key(1), batch, cfg)
    worlds = jax.tree.map(lambda x: np.broadcast_to(x, (batch,) + np.shape(x)), make_world(cfg))
    return cfg, (jax.random.key(3), mjx_model(cfg), genomes, worlds, model_params(cfg))


def timed_calls(compiled, args) -> tuple[float, object]:
    """(the median wall time of three calls after a first, the stats of the last)."""
    times = []
    for _ in range(4):
        begin = time.perf_counter()
        stats = jax.block_until_ready(compiled(*args)[0])
        times.append(time.perf_counter() - begin)
    return statistics.median(times[1:]), stats


def measure(name: str, quick: bool) -> tuple[dict, list[np.ndarray]]:
    n = 16 if quick else EPISODES
    cfg, args = rollout_inputs(name, n, quick)
    kernels = control_step_kernels(cfg, 8 if quick else KERNEL_BATCH)
    start = time.perf_counter()
    lowered = _evaluator(static_part(cfg), 0, None).lower(*args)
    traced = time.perf_counter()
    compiled = lowered.compile()
    built = time.perf_counter()
    rollout_s, stats = timed_calls(compiled, args)
    leaves = [np.asarray(x) for x in jax.tree.leaves(stats)]
    return {
        "episodes": n,
        "control_steps": cfg.sim.num_control_steps,
        "kernels": kernels["kernels"],
        "kernel_batch": kernels["batch"],
        "by_stage": kernels["by_stage"],
        "trace_lower_s": traced - start,
        "compile_s": built - traced,
        "rollout_s": rollout_s,
        "us_per_step": rollout_s / cfg.sim.num_control_steps * 1e6,
        "stats_sha": hashlib.sha256(b"".join(x.tobytes() for x in leaves)).hexdigest()[:16],
        "fitness_mean": float(np.nanmean(leaves[0])),
    }, leaves


def main() -> None:
    tag, out, quick = sys.argv[1], sys.argv[2], "--quick" in sys.argv[3:]
    if "--without-collision" in sys.argv[3:]:
        env.resolve = lambda model, data, moved, mode, wedge_rule: (moved, jnp.array(False))
    found, arrays = {"device": jax.devices()[0].device_kind, "jax": jax.__version__, "tag": tag}, {}
    for name in ("phototaxis", "rf_localization"):
        found[name], leaves = measure(name, quick)
        arrays.update({f"{name}_{i}": x for i, x in enumerate(leaves)})
        print(tag, name, json.dumps(found[name]), flush=True)
    np.savez(f"{out}.npz", **arrays)
    with open(f"{out}.json", "w", encoding="utf-8") as f:
        json.dump(found, f, indent=1)


if __name__ == "__main__":
    main()
