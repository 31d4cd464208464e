"""What the commands that read runs and write one table share (compare, ablation, heldout): their flags, and the
one-line refusal of a --notes file that is not there."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def table_parser(
    prog: str, description: str, runs: str, notes: str | None = None, printed: bool = False
) -> argparse.ArgumentParser:
    """RUNS... --out FILE.md [--notes FILE.md]; `runs` and `notes` are the help of those (no --notes: None);
    `printed`: --out may be left out, and the table is only printed."""
    parser = argparse.ArgumentParser(prog=prog, description=description)
    parser.add_argument("runs", nargs="+", help=runs)
    where = "; none: print the table, write nothing" if printed else ""
    parser.add_argument("--out", required=not printed, help=f"Markdown file to write (JSON beside it){where}")
    if notes is not None:
        parser.add_argument("--notes", help=notes)
    return parser


def notes_missing(args: argparse.Namespace) -> bool:
    """Whether --notes names a file that is not there (said in one line on stderr)."""
    if args.notes and not Path(args.notes).is_file():
        print(f"error: --notes {args.notes}: not found", file=sys.stderr)
        return True
    return False
