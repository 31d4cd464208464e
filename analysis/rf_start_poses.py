"""How an RF-localization front fares from each named start (Table 6): the run's tested controllers, --trials
episodes each, episodes run to --episode-s; success within 60 s (the table's criterion) and within the whole
episode, and where the failures stand at 60 s.

    python -m analysis.rf_start_poses results/rf_localization > rf_start_poses.txt   # 20 s on 2 CPU cores
"""

from __future__ import annotations

import sys

import jax
import numpy as np

from analysis.study import parser, repeated, run_world, samples_within

TABLE_S = 60.0  # s: the tables count a success within the paper's 60 s episodes (Table 1)


def main(argv: list[str] | None = None) -> int:
    p = parser(__doc__.split("\n\n")[0])
    p.add_argument("--trials", type=int, default=10, help="episodes per controller and start")
    p.add_argument("--record-every", type=int, default=16, help="control periods between recorded poses")
    p.add_argument("--starts", default="TL,TR,BL,BR,CO", help="named start poses, comma separated")
    args = p.parse_args(argv)
    env, tested = run_world(args.run, args.episode_s)
    genomes = repeated(tested, args.trials)  # (trials, K, ...)
    emitter = np.asarray(env.world().source_xy[0])
    last = env.cfg.sim.num_control_steps // args.record_every  # the last recorded sample
    at_table = min(samples_within(TABLE_S, args.record_every, env.cfg.sim.control_period), last)
    print(f"{tested.run.size} controllers, hidden units {sorted(tested.hidden.tolist())}")
    for start in args.starts.split(","):
        world = env.world(start=start)
        stats, paths = env.evaluate(jax.random.key(11), genomes, world, record_every=args.record_every)
        first = np.asarray(stats.first_reach_s[..., 0])
        in_table, in_episode = np.isfinite(first) & (first <= TABLE_S), np.isfinite(first)
        failed = np.asarray(paths)[:, :, at_table, :2][~in_table]
        distance = np.linalg.norm(failed - emitter, axis=-1)
        per_controller = in_table.mean(0)
        never = sorted(tested.hidden[per_controller == 0].tolist())
        print(
            f"{start}: success within {TABLE_S:g} s {100 * in_table.mean():.1f} %, within {args.episode_s:g} s "
            f"{100 * in_episode.mean():.1f} %; {failed.shape[0]} failures, at {TABLE_S:g} s a median "
            f"{np.median(distance) if distance.size else 0:.2f} m from the emitter; controllers that never succeed: "
            f"{len(never)} (hidden units {never}), that always do: {(per_controller == 1).sum()}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
