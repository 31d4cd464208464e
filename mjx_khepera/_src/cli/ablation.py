"""mjx-khepera ablation: the model choices side by side, from experiment folders: one row per sweep variant or single
run, test success with a 95 % interval (mjx_khepera._src.reporting.ablation_table). A run that failed its validity
checks is left out, and named. Exit codes: 0 done, 1 a file-system fault, 2 a bad input (a missing or corrupt
summary.json, an --out another command owns), 3 a run left out as invalid."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mjx_khepera._src.cli import hooks
from mjx_khepera._src.cli.common import notes_missing, table_parser


def build_parser() -> argparse.ArgumentParser:
    runs = "experiment folders (sweeps first, each with summary.json)"
    notes = "a Markdown file to put before the tables (what was decided, and why)"
    return table_parser("mjx-khepera ablation", __doc__, runs, notes)


@hooks.command
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    hooks.install()
    from mjx_khepera._src.cli.summaries import guarded
    from mjx_khepera._src.reporting.ablation_table import ablate, rows_of  # after --help: its imports take a moment

    if notes_missing(args):
        return 2
    return guarded(
        args.runs,
        args.out,
        "mjx-khepera ablation",
        lambda kept, left_out: ablate(kept, args.out, args.notes, left_out),
        lambda folder, _: rows_of(Path(folder), {}),
    )


if __name__ == "__main__":
    sys.exit(main())
