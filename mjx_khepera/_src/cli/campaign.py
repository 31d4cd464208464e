"""mjx-khepera campaign FILE.yaml: a list of runs, benchmarks and tables, run in order, resumable anywhere.

A finished step is skipped, an interrupted run continues from its checkpoint, a failed step is reported and the
rest go on. Ctrl-C, SIGTERM or --time-limit stop the step in hand at its next checkpoint; the same command again
continues where it stopped (the results are those of an uninterrupted campaign on the same device). Writes
OUT/campaign.json (each step's status, wall time, device and commit), OUT/campaign.md (one page) and
OUT/logs/STEP.log. Exit codes: 0 every step finished, 1 a step failed (or a file-system fault), 2 a bad input,
130 stopped with steps left.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from mjx_khepera._src.cli import hooks
from mjx_khepera._src.config import ConfigError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mjx-khepera campaign", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("file", help="the campaign's YAML file (campaigns/*.yaml)")
    parser.add_argument("--out", help="its folder (default: runs/campaigns/NAME, NAME the file's stem)")
    parser.add_argument("--dry-run", action="store_true", help="print the plan and its time estimate; run nothing")
    parser.add_argument("--only", nargs="+", metavar="STEP", default=[], help="run only these steps")
    parser.add_argument("--archive", metavar="FILE.tgz", help="then write the folder, plots left out, as one file")
    parser.add_argument("--time-limit", type=float, metavar="S", help="stop (resumably) after S seconds")
    parser.add_argument(
        "--cache", help="the compilation cache the steps share (default: $MJX_KHEPERA_CACHE, else the commands')"
    )
    parser.add_argument("--quiet", action="store_true", help="the steps' own output only in their logs")
    return parser


@hooks.command
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    hooks.install()
    from mjx_khepera._src.campaign import execute, plan  # noqa: PLC0415
    from mjx_khepera._src.cli.summaries import one_line_faults  # noqa: PLC0415

    def checked_run() -> int:
        campaign = plan.load_campaign(args.file)
        check_step_flags(campaign, args.file)
        unknown = [n for n in args.only if n not in {s.name for s in campaign.steps}]
        if unknown:
            raise ConfigError(f"--only {unknown[0]}: no such step in {args.file}")
        if args.time_limit is not None and not 0 < args.time_limit < math.inf:  # NaN fails it too
            raise ConfigError(f"--time-limit: a positive number of seconds, got {args.time_limit:g}")
        out = Path(args.out or f"runs/campaigns/{campaign.path.stem}")
        archive = _archive_path(args.archive) if args.archive else None
        _check_own_folder(out)
        if args.dry_run:
            return dry_run(campaign, out, args.only)
        code = execute.run_campaign(campaign, out, args.only, args.time_limit, _cache(args), args.quiet)
        if archive is not None:
            size = execute.archive(out, archive)
            print(f"archive: {args.archive} ({size / 2**20:.1f} MiB)")
        return code

    return one_line_faults(checked_run, "the campaign stopped", signals=False)  # its steps handle their own stops


def check_step_flags(campaign, file: str) -> None:
    """Each step's command line parsed by its command's own parser, so that a flag it does not take, or a value of
    the wrong form, fails when the campaign loads rather than when the step runs."""
    import contextlib  # noqa: PLC0415
    import importlib  # noqa: PLC0415
    import io  # noqa: PLC0415

    from mjx_khepera._src.campaign.execute import command  # noqa: PLC0415
    from mjx_khepera._src.cli import COMMANDS  # noqa: PLC0415

    for i, step in enumerate(campaign.steps):
        parser = importlib.import_module(COMMANDS[step.kind][0]).build_parser()
        said = io.StringIO()
        try:
            with contextlib.redirect_stderr(said):
                parser.parse_args(command(step, Path("OUT"), Path("OUT") / step.name)[4:])  # after -m mjx_khepera KIND
        except SystemExit:
            words = said.getvalue().strip().splitlines()
            said_last = words[-1] if words else f"{list(step.args)}: not flags its command takes"
            raise ConfigError(f"campaign {file}: steps[{i}] ({step.name}).args: {said_last}") from None


def _archive_path(text: str) -> Path:
    """--archive's file, checked before anything runs: a new .tgz, never a file that is already there."""
    from mjx_khepera._src.experiment.outdir import check_not_owned  # noqa: PLC0415

    path = Path(text)
    if not path.name.endswith((".tgz", ".tar.gz")):
        raise ConfigError(f"--archive {text}: name a .tgz file")
    check_not_owned(path, "mjx-khepera campaign", "--archive")  # a folder, or a file another command owns
    if path.exists():
        raise ConfigError(f"--archive {text}: exists; an archive never replaces a file: remove it or name another")
    return path


def _check_own_folder(out: Path) -> None:
    """A campaign writes into a folder of its own, never into one another command marked (a run's, a replay's)."""
    from mjx_khepera._src.experiment.outdir import read_marker  # noqa: PLC0415

    marker = read_marker(out) if out.is_dir() else None
    if marker is not None:
        raise ConfigError(f"--out {out}: is the folder of `{marker['made_by']}`; a campaign needs a folder of its own")


def _cache(args: argparse.Namespace) -> Path:
    from mjx_khepera._src.compile_cache import cache_folder  # noqa: PLC0415

    return Path(args.cache or cache_folder())


def dry_run(campaign, out: Path, only: list[str]) -> int:
    """The plan, each step's state in `out` and its estimate here and on one H100."""
    from mjx_khepera._src.campaign import estimate, execute  # noqa: PLC0415

    steps = [s for s in campaign.steps if not only or s.name in only]
    state = execute.read_state(out, campaign) if (out / execute.STATE).is_file() else None
    platform = execute.probe_device()
    here = estimate.profile_for(platform.split(":")[0], os.cpu_count())
    local, h100 = (
        estimate.campaign_seconds(campaign, here, steps),
        estimate.campaign_seconds(campaign, estimate.H100, steps),
    )
    print(f"campaign {campaign.path} into {out} ({len(steps)} steps); estimates from the rates measured on {here.name} "
          f"(this machine: {platform}) and on {estimate.H100.name}")  # fmt: skip
    width = max(len(s.name) for s in steps)
    for step, a, b in zip(steps, local, h100):
        status = state.steps[step.name].status if state else "pending"
        target = " ".join(step.target)
        times = f"here {_minutes(a):>8}  H100 {_minutes(b):>8}"
        print(f"  {step.name:<{width}}  {step.kind:<9} {status:<11} {times}  {target}")
    left = [i for i, s in enumerate(steps) if not state or state.steps[s.name].status not in execute.FINISHED]
    print(f"left: {len(left)} steps, about {_minutes(sum(local[i] for i in left))} here and "
          f"{_minutes(sum(h100[i] for i in left))} on one H100")  # fmt: skip
    return 0


def _minutes(seconds: float) -> str:
    return f"{seconds / 60:.1f} min" if seconds < 5400 else f"{seconds / 3600:.1f} h"


if __name__ == "__main__":
    sys.exit(main())
