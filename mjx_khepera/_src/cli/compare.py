"""mjx-khepera compare: PDE-EMO against the baselines, from experiments' summary.json files: one row per
(behaviour, algorithm) with the spread over repeats (mjx_khepera._src.reporting.comparison). A run that failed its
validity checks is left out, and named. Without --out the table is printed and nothing written. Exit codes: 0 done,
1 a file-system fault, 2 a bad input (a missing or corrupt summary.json, an --out another command owns), 3 a run left
out as invalid."""

from __future__ import annotations

import argparse
import sys

from mjx_khepera._src.cli import hooks
from mjx_khepera._src.cli.common import table_parser


def build_parser() -> argparse.ArgumentParser:
    runs = "experiment output folders (each with summary.json)"
    return table_parser("mjx-khepera compare", __doc__, runs, printed=True)


@hooks.command
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    hooks.install()
    from mjx_khepera._src.cli.summaries import guarded
    from mjx_khepera._src.reporting.comparison import compare, row  # after --help: its imports take a moment

    return guarded(
        args.runs,
        args.out,
        "mjx-khepera compare",
        lambda kept, left_out: compare(kept, args.out, left_out),
        lambda _, summary: row(summary),
    )


if __name__ == "__main__":
    sys.exit(main())
