"""mjx-khepera landscape CONFIG: the objective checked before an evolution is spent on it. A panel of reference
controllers (hand-wired vehicles over a grid, a straight dash, a wide curve, and with --runs the evolved members of
finished runs) runs the evolution's episodes under the config's objective; for each: fitness, success and time
taken, then the rank correlation of fitness and success and whether the fittest controllers are the ones that
succeed. A sweep (--set 'sweep=[{...}, {...}]') compares many readings in one program. No evolution: about a
minute a setting on 2 CPU cores. Exit codes: 0 done, 1 a file-system fault, 2 a bad input.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from mjx_khepera._src.cli import hooks
from mjx_khepera._src.config import ConfigError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="mjx-khepera landscape", description=__doc__)
    parser.add_argument("config", help="the experiment's YAML config (configs/*.yaml)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override (repeatable)")
    parser.add_argument("--runs", nargs="+", default=[], metavar="DIR", help="finished runs whose members join")
    parser.add_argument("--members", choices=("fittest", "paper"), default="fittest",
                        help="which members of each run join: its fittest, or step 3.2's set")  # fmt: skip
    parser.add_argument("--episodes", type=int, default=24, help="episodes per controller and setting")
    parser.add_argument("--seed", type=int, default=0, help="the episodes' key")
    parser.add_argument("--out", help="Markdown file to write (JSON beside it); none: print the summary")
    return parser


@hooks.command
def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)
    hooks.install()
    from mjx_khepera._src.cli.summaries import one_line_faults  # noqa: PLC0415

    return one_line_faults(lambda: _landscape(args, argv), "nothing more was written")


def _landscape(args: argparse.Namespace, argv: list[str]) -> int:
    from mjx_khepera._src.cli.summaries import check_outputs  # noqa: PLC0415
    from mjx_khepera._src.compile_cache import enable_compilation_cache  # noqa: PLC0415
    from mjx_khepera._src.experiment.landscape import landscape  # noqa: PLC0415
    from mjx_khepera._src.experiment.load import load_experiment  # noqa: PLC0415
    from mjx_khepera._src.files import write_table  # noqa: PLC0415
    from mjx_khepera._src.reporting.landscape_results import LandscapeContext, as_json  # noqa: PLC0415
    from mjx_khepera._src.reporting.landscape_table import landscape_markdown, summary_table  # noqa: PLC0415

    if args.episodes < 1:
        raise ConfigError(f"--episodes: must be at least 1, got {args.episodes}")
    runs = [Path(r) for r in args.runs]
    for run in runs:
        if not (run / "genomes.npz").is_file():
            raise ConfigError(f"--runs {run}: no genomes.npz (not a finished run's folder)")
    if args.out:
        check_outputs(args.out, "landscape")
    cfg = load_experiment(args.config, args.set)
    hooks.say_device()
    enable_compilation_cache()
    results = landscape(cfg, runs, args.members, args.episodes, args.seed)
    panel = (
        f"Evolved members: each run's {args.members} of {', '.join(map(str, runs))}, evolved under that run's own "
        "settings, not each row's: a row says what its setting rewards in them, not what a search under it finds "
        "(measured: two lamps that lifted them evolved worse than the base, results/ablation/notes.md)."
        if runs
        else ""
    )
    context = LandscapeContext(shlex.join(["mjx-khepera", "landscape", *argv]), args.episodes, args.seed, panel)
    if args.out is None:
        print(summary_table(results))
        return 0
    data = {"context": as_json(context), "settings": [as_json(r) for r in results]}
    write_table(args.out, landscape_markdown(results, context) + "\n", data)
    print(f"done: {args.out}, {Path(args.out).with_suffix('.json')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
