"""python -m mjx_khepera.replay RUN_DIR: a finished run's controllers reloaded from its genomes.npz and tested
again as the pipeline tested them (the same key, so the same episodes), their paths drawn, and with --gif the
fittest controller's first test episode animated. Writes into --out (default RUN_DIR/replay): replay.json (the
tests' sections), the paths' PNGs, and fittest.gif."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m mjx_khepera.replay", description=__doc__, formatter_class=argparse.ArgumentDefaultsHelpFormatter
    )
    parser.add_argument("run", type=Path, help="a run's folder (config.json, summary.json, genomes.npz)")
    parser.add_argument("--out", type=Path, help="where to write (none: RUN_DIR/replay)")
    parser.add_argument("--gif", action="store_true", help="animate the fittest controller's first test episode")
    parser.add_argument("--frames", type=int, default=40, help="frames of the GIF")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    missing = [name for name in ("config.json", "summary.json", "genomes.npz") if not (args.run / name).is_file()]
    if missing:
        print(f"error: {args.run} is not a finished run's folder (no {', '.join(missing)})", file=sys.stderr)
        return 2
    out = args.out or args.run / "replay"
    if out.exists() and any(out.iterdir()):
        print(f"error: --out {out} is not empty; choose another --out", file=sys.stderr)
        return 2
    from mjx_khepera.config import ConfigError  # noqa: PLC0415 (after --help: JAX takes a moment)

    try:
        replayed = _replay(args.run, out, args.gif, args.frames)
    except ConfigError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    print(f"replayed into {out}: {', '.join(sorted(p.name for p in replayed))}")
    return 0


def _replay(run: Path, out: Path, gif: bool, frames: int) -> list[Path]:

    from mjx_khepera.config import with_defaults  # noqa: PLC0415
    from mjx_khepera.experiment import check, replay  # noqa: PLC0415
    from mjx_khepera.files import write_json  # noqa: PLC0415
    from mjx_khepera.reporting.report import write_plots  # noqa: PLC0415
    from mjx_khepera.sim.arena import make_world  # noqa: PLC0415

    cfg = check(with_defaults(json.loads((run / "config.json").read_text())))
    summary = json.loads((run / "summary.json").read_text())
    final = replay.load_final(run / "genomes.npz")
    tested = replay.fittest_first(replay.load_controllers(run / "genomes.npz", cfg.evaluation.test_controllers))
    again = replay.replay(cfg, *final)
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "replay.json", again.sections)
    write_plots(out, summary, again.trajectories, cfg)
    if gif:  # the paths come fittest first, as `tested` is sorted
        period = cfg.output.record_every * cfg.env.sim.control_period
        path = again.trajectories["tests"][0]
        title = f"fittest: run {tested.run[0] + 1}, {tested.hidden[0]} hidden units"
        world = make_world(cfg.env, obstacles=False)
        replay.animate(cfg.env, world, path, out / "fittest.gif", period, frames=frames, title=title)
    return list(out.iterdir())


if __name__ == "__main__":
    sys.exit(main())
