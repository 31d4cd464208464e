"""mjx-khepera paper: the whole paper in one command. Both experiments at the paper's settings
(configs/phototaxis.yaml, configs/rf_localization.yaml), each as `python -m mjx_khepera.run` runs it, into
OUT/phototaxis and OUT/rf_localization; then one report beside the paper's Tables 2-8, OUT/paper/report.md (the
hand-wired ceiling beside each experiment's tests: its best Braitenberg vehicle, about a minute), with
OUT/paper/summary.json (the whole command's wall time, each experiment's headline). Exit codes as the run
command's: 0 done, 2 a bad input, 3 a run that its validity checks reject.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from mjx_khepera._src.cli import hooks

BEHAVIOURS = ("phototaxis", "rf_localization")
FLAGS = {  # passed on to each run
    "--resume": "continue interrupted runs",
    "--overwrite": "replace the results in OUT",
    "--quiet": "no progress lines",
    "--no-cache": "keep no compiled programs on disk",
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mjx-khepera paper", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--out",
        default="runs/paper",
        help="folder for the two experiments and paper/ (default: runs/paper; the committed ones: --out results)",
    )
    parser.add_argument("--configs", default="configs", help="folder holding phototaxis.yaml and rf_localization.yaml")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override, for both runs")
    for flag, words in FLAGS.items():
        parser.add_argument(flag, action="store_true", help=words)
    return parser


@hooks.command
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    hooks.install()
    from mjx_khepera._src.cli import run  # after --help: JAX takes a moment

    start, out, worst = time.perf_counter(), Path(args.out), 0
    flags = [f for f in FLAGS if getattr(args, f[2:].replace("-", "_"))]
    for behaviour in BEHAVIOURS:
        config = Path(args.configs) / f"{behaviour}.yaml"
        sets = [item for s in args.set for item in ("--set", s)]
        code = run.main(["--config", str(config), "--out", str(out / behaviour), *sets, *flags])
        if code not in (0, 3):  # a bad input: the run said which, one line
            return code
        worst = max(worst, code)
    from mjx_khepera._src.cli.heldout import hand_wired_ceilings
    from mjx_khepera._src.reporting.paper_report import write_paper_report

    folders = {b: out / b for b in BEHAVIOURS}
    wall = time.perf_counter() - start
    write_paper_report(out / "paper", folders, wall, hand_wired_ceilings([str(f) for f in folders.values()]))
    print(f"done: {out / 'paper' / 'report.md'} (both experiments in {wall:.0f} s)")
    return worst


if __name__ == "__main__":
    sys.exit(main())
