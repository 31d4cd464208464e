"""mjx-khepera heldout: the paper's tables on held-out seeds, every row with its 95 % interval, under each reading of
the tested set (mjx_khepera._src.reporting.heldout_tables). A run that fails its validity checks (judged by the current
rule) is left out, and named. Exit codes: 0 done, 1 a file-system fault, 2 a bad input (a folder that is missing,
unreadable or not on held-out seeds; an --out another command owns), 3 a run left out as invalid."""

from __future__ import annotations

import argparse
import sys

from mjx_khepera._src.cli import hooks
from mjx_khepera._src.cli.common import notes_missing, table_parser


def build_parser() -> argparse.ArgumentParser:
    runs = "experiment folders on held-out seeds (summary.json, controllers.csv)"
    parser = table_parser("mjx-khepera heldout", __doc__, runs, "a Markdown file to put before the tables")
    parser.add_argument(
        "--ceiling",
        action="store_true",
        help="also run the task's hand-wired vehicles under each behaviour's config and give the best beside the "
        "evolved figures (about a minute on 2 CPU cores)",
    )
    return parser


@hooks.command
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    hooks.install()
    from mjx_khepera._src.cli.summaries import guarded  # after --help: imports take a moment
    from mjx_khepera._src.reporting.heldout_tables import held_out_protocol, heldout, shortfalls

    if notes_missing(args):
        return 2

    def body(kept: list[str], left_out: dict[str, str]) -> int:
        ceilings = hand_wired_ceilings(kept) if args.ceiling else None
        short = shortfalls(heldout(kept, args.out, args.notes, left_out, ceilings))
        print(f"wrote {args.out}; rows short of the paper: {', '.join(short) if short else 'none'}")
        return 0

    return guarded(args.runs, args.out, "mjx-khepera heldout", body, held_out_protocol)


def hand_wired_ceilings(folders: list[str]) -> dict:
    """behaviour -> the hand-wired ceiling under the config of its first run (`landscape.hand_wired_ceiling`)."""
    from pathlib import Path  # noqa: PLC0415

    from mjx_khepera._src.compile_cache import enable_compilation_cache  # noqa: PLC0415
    from mjx_khepera._src.experiment.landscape import hand_wired_ceiling  # noqa: PLC0415
    from mjx_khepera._src.reporting.result_files import read_summary  # noqa: PLC0415

    enable_compilation_cache()
    configs: dict = {}
    for folder in folders:
        summary = read_summary(Path(folder) / "summary.json")
        configs.setdefault(summary.behaviour, summary.config)
    return {b: c for b, cfg in configs.items() if (c := hand_wired_ceiling(cfg)) is not None}


if __name__ == "__main__":
    sys.exit(main())
