"""How phototaxis fronts miss the lamp: a run's tested controllers (optionally its first --runs repeats only) from
--trials random starts each, episodes run to --episode-s; success by radius and by time from the closest approach
to the lamp, sampled every --record-every control periods (the tables count within 0.15 m and 60 s, every step);
and where the misses stand at 60 s: against which wall, facing it, and whether they moved in the last 10 s.

    python -m analysis.phototaxis_misses results/ablation/phototaxis_family --runs 40   # a minute on 2 CPU cores
"""

from __future__ import annotations

import sys

import jax
import numpy as np

from analysis.study import parser, repeated, run_world, samples_within

TABLE_S, TABLE_RADIUS_M = 60.0, 0.15  # the tables' success: within 0.15 m of the lamp in a 60 s episode
WALL_GAP_M, FACING_DEG, STILL_M, STILL_S = 0.005, 30.0, 0.05, 10.0  # "against", "facing" and "still" below
WALLS = {"east": 0.0, "north": 90.0, "west": 180.0, "south": 270.0}  # each wall's outward normal, as a heading


def against_walls(end: np.ndarray, before: np.ndarray, half: float, body_radius: float) -> dict[str, np.ndarray]:
    """Poses (N, 3) at the table's 60 s (`end`) and STILL_S earlier (`before`): for each wall, which stand within
    WALL_GAP_M of touching it; "facing": which of those head within FACING_DEG of its outward normal (pushing
    into it); "still": which moved less than STILL_M in those seconds."""
    limit = half - body_radius - WALL_GAP_M
    x, y, heading = end[:, 0], end[:, 1], np.degrees(end[:, 2])
    at = {"east": x > limit, "north": y > limit, "west": x < -limit, "south": y < -limit}
    facing = np.zeros(len(end), bool)
    for wall, normal in WALLS.items():
        facing |= at[wall] & (np.abs((heading - normal + 180.0) % 360.0 - 180.0) <= FACING_DEG)
    still = np.linalg.norm(end[:, :2] - before[:, :2], axis=-1) < STILL_M
    return at | {"facing": facing, "still": still}


def main(argv: list[str] | None = None) -> int:
    p = parser(__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, help="only the run's first RUNS repeats (none: every one)")
    p.add_argument("--trials", type=int, default=20, help="random starts per controller")
    p.add_argument("--record-every", type=int, default=4, help="control periods between recorded poses")
    p.add_argument("--radii", default="0.1,0.15,0.2,0.25,0.3", help="success radii (m), comma separated")
    args = p.parse_args(argv)
    env, tested = run_world(args.run, args.episode_s)
    keep = tested.run < (args.runs if args.runs is not None else tested.run.max() + 1)
    genomes = repeated(tested, args.trials, keep)  # (trials, K, ...)
    _, paths = env.evaluate(jax.random.key(21), genomes, record_every=args.record_every)
    lamp = np.asarray(env.world().source_xy[0])
    distance = np.linalg.norm(np.asarray(paths)[..., :2] - lamp, axis=-1)  # (trials, K, samples)
    in_table = samples_within(TABLE_S, args.record_every, env.cfg.sim.control_period)
    closest_table, closest = distance[..., : in_table + 1].min(-1), distance.min(-1)
    runs = tested.run[keep]
    print(f"{keep.sum()} controllers of {np.unique(runs).size} runs x {args.trials} random starts; success = closest")
    print(f"| radius m | within {TABLE_S:g} s % | within {args.episode_s:g} s % | runs whose whole front succeeds |")
    print("|---|---|---|---|")
    for radius in map(float, args.radii.split(",")):
        ok = closest_table <= radius
        whole_runs = sum(bool(ok[:, runs == r].all()) for r in np.unique(runs))
        print(f"| {radius:g} | {100 * ok.mean():.1f} | {100 * (closest <= radius).mean():.1f} | {whole_runs} |")
    missed = closest_table > TABLE_RADIUS_M
    if missed.any():
        print(
            f"misses at {TABLE_RADIUS_M} m / {TABLE_S:g} s: {missed.sum()}; their closest approach: median "
            f"{np.median(closest_table[missed]):.2f} m, quartiles "
            f"{np.percentile(closest_table[missed], [25, 75]).round(2)}"
        )
        _print_where(np.asarray(paths), missed, in_table, args.record_every, env)
    by_run = [100 * (closest_table[:, runs == r] <= TABLE_RADIUS_M).mean() for r in np.unique(runs)]
    print(
        f"per-run success ({TABLE_RADIUS_M} m, {TABLE_S:g} s): mean {np.mean(by_run):.1f} %, runs below 50 %: "
        f"{sum(x < 50 for x in by_run)}, at 100 %: {sum(x == 100 for x in by_run)}"
    )
    return 0


def _print_where(paths: np.ndarray, missed: np.ndarray, in_table: int, record_every: int, env) -> None:
    """One line: where the missed episodes stand at 60 s, or at their end if shorter (`against_walls`)."""
    at = min(in_table, paths.shape[-2] - 1)
    earlier = max(at - samples_within(STILL_S, record_every, env.cfg.sim.control_period), 0)
    where = against_walls(paths[..., at, :][missed], paths[..., earlier, :][missed], env.cfg.arena.half,
                          env.cfg.robot.body_radius)  # fmt: skip
    pct = lambda mask: f"{100 * mask.mean():.0f} %"  # noqa: E731
    walls = ", ".join(f"{wall} {pct(where[wall])}" for wall in WALLS)
    pushing = where["facing"] & where["still"]
    print(f"misses at 60 s: against a wall {pct(np.any([where[w] for w in WALLS], 0))} ({walls}); facing it and "
          f"still (moved < {STILL_M * 100:g} cm in the last {STILL_S:g} s) {pct(pushing)}")  # fmt: skip


if __name__ == "__main__":
    sys.exit(main())
