"""python -m mjx_khepera.heldout: the paper's tables on held-out seeds, every row with its 95 % interval, under each
reading of the tested set (mjx_khepera.reporting.heldout). Exit 0, or 2 for a folder that is missing, unreadable or
not held out."""

from __future__ import annotations

import argparse
import sys


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m mjx_khepera.heldout", description=__doc__)
    parser.add_argument("runs", nargs="+", help="experiment folders on held-out seeds (summary.json, controllers.csv)")
    parser.add_argument("--out", required=True, help="Markdown file to write (JSON beside it)")
    parser.add_argument("--notes", help="a Markdown file to put before the tables")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from mjx_khepera.reporting.heldout import HeldOutError, heldout, shortfalls  # after --help: imports take a moment

    try:
        data = heldout(args.runs, args.out, args.notes)
    except (HeldOutError, OSError, KeyError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    short = shortfalls(data)
    print(f"wrote {args.out}; rows short of the paper: {', '.join(short) if short else 'none'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
