"""Where a run's robots went deepest into a wall or obstacle: its static tests (Tables 4-7) run again exactly as the
pipeline ran them (the same key, so the same episodes and recorded paths), and the --top deepest recorded poses
listed with their world, controller, time, position and the boxes they touch. summary.json's
`checks.max_penetration_m` is the deeper of the first row's depth (at the run's own --episode-s) and the moving
source's.

    python -m analysis.deepest_penetration results/heldout/phototaxis   # 15 min on 2 CPU cores
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from mjx_khepera._src.evolution.settings import run_plan, run_settings
from mjx_khepera._src.experiment import assess, load_experiment
from mjx_khepera._src.experiment.retest import load_final
from mjx_khepera._src.sim.arena import arena_boxes, box_distances, mjx_model, stack_worlds

BOXES = ("north wall", "south wall", "east wall", "west wall")  # arena_boxes' order, then the obstacles


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run", type=Path, help="a finished run's folder (config.json, genomes.npz)")
    p.add_argument("--top", type=int, default=8, help="how many of the deepest episodes to list")
    p.add_argument("--episode-s", type=float, help="episode length (s) (default: the run's)")
    args = p.parse_args(argv)
    episode = [] if args.episode_s is None else [f"env.sim.episode_s={args.episode_s}"]
    cfg = load_experiment(args.run / "config.json", episode)
    population, objectives = load_final(args.run / "genomes.npz")
    everyone = assess.pick(population, objectives, np.ones(objectives.shape[:2], bool))
    plan = run_plan(cfg)
    trials = assess.static_trials(
        assess.tests_key(plan), mjx_model(cfg.env), everyone, run_settings(plan), assess.test_plan(plan)
    )
    envs, paths, world_index = trials.worlds, trials.paths, trials.world_index
    obstacles = np.asarray(stack_worlds([e.world for e in envs]).obstacle_xy)[world_index]
    depth = _depths(np.asarray(paths)[..., :2], arena_boxes(np, cfg.env.arena, obstacles), cfg.env.robot.body_radius)
    deepest = depth.max(-1).max(-1)  # (K, N)
    print(f"{deepest.size} episodes of {everyone.run.size} controllers, a pose every {cfg.output.record_every} "
          f"control periods; deepest {deepest.max() * 1000:.2f} mm")  # fmt: skip
    print("| mm | world | controller (run, member) | t s | x, y m | touching (mm) |")
    print("|---|---|---|---|---|---|")
    for flat in np.argsort(-deepest, axis=None)[: args.top]:
        k, n = np.unravel_index(flat, deepest.shape)
        t = int(depth[k, n].max(-1).argmax())
        touching = ", ".join(f"{_box(b)} {depth[k, n, t, b] * 1000:.2f}" for b in np.flatnonzero(depth[k, n, t] > 0))
        seconds = t * cfg.output.record_every * cfg.env.sim.control_period
        x, y = np.asarray(paths)[k, n, t, :2]
        world = envs[world_index[n]]
        print(f"| {deepest[k, n] * 1000:.2f} | {world.family} {world.name} | {everyone.run[k]}, {everyone.member[k]} "
              f"| {seconds:.1f} | {x:.3f}, {y:.3f} | {touching} |")  # fmt: skip
    return 0


def _depths(points: np.ndarray, boxes: np.ndarray, radius: float) -> np.ndarray:
    """m: how deep the body at each point (K, N, T, 2) is inside each of its world's boxes (N, B, 4): (K, N, T, B)."""
    out = np.empty(points.shape[:3] + boxes.shape[1:2], np.float32)
    for n in range(points.shape[1]):  # a column at a time: the whole batch at once would not fit in memory
        out[:, n] = np.maximum(radius - box_distances(points[:, n], boxes[n]), 0.0)
    return out


def _box(index: int) -> str:
    return BOXES[index] if index < len(BOXES) else f"obstacle {index - len(BOXES) + 1}"


if __name__ == "__main__":
    sys.exit(main())
