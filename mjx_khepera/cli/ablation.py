"""python -m mjx_khepera.ablation: the model choices side by side, from experiment folders: one row per sweep
variant or single run, test success with a 95 % interval (mjx_khepera.reporting.ablation_table). Exit codes: 0 done, 1 a
file-system fault, 2 a bad input (a missing or corrupt summary.json, an --out another command owns)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mjx_khepera.cli import hooks


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m mjx_khepera.ablation", description=__doc__)
    parser.add_argument("runs", nargs="+", help="experiment folders (sweeps first, each with summary.json)")
    parser.add_argument("--out", required=True, help="Markdown file to write (JSON beside it)")
    parser.add_argument("--notes", help="a Markdown file to put before the tables (what was decided, and why)")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    hooks.install()
    from mjx_khepera.reporting.ablation_table import ablate, rows_of  # after --help: its imports take a moment
    from mjx_khepera.summaries import guarded

    if args.notes and not Path(args.notes).is_file():
        print(f"error: --notes {args.notes}: not found", file=sys.stderr)
        return 2

    return guarded(
        args.runs,
        args.out,
        "python -m mjx_khepera.ablation",
        lambda: ablate(args.runs, args.out, args.notes),
        lambda folder, _: rows_of(Path(folder), {}),
    )


if __name__ == "__main__":
    sys.exit(main())
