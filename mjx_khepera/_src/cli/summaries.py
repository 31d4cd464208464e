"""What the commands share at their edge: each run's summary.json read and checked, invalid runs left out of the
tables (`invalid_reasons`), the --out paths compare, ablation and heldout write (FILE and FILE.json beside it)
refused where another command owns them, and every fault one line (`one_line_faults`)."""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable
from pathlib import Path


def settled_summary(folder: str | Path):
    """A run folder's summary (`reporting.results.Summary`), the folder settled first (a killed command's leftovers
    put back), or a ConfigError naming the file and what is wrong with it."""
    from mjx_khepera._src.experiment.outdir import settle  # noqa: PLC0415
    from mjx_khepera._src.reporting import result_files  # noqa: PLC0415

    for note in settle(Path(folder)):
        print(f"note: {folder}: {note}", file=sys.stderr)
    return result_files.read_summary(Path(folder) / "summary.json")


def check_outputs(out: str | Path, writer: str) -> None:
    """`out` (Markdown) and the JSON beside it may be written by `writer`."""
    from mjx_khepera._src.config import ConfigError  # noqa: PLC0415
    from mjx_khepera._src.experiment.outdir import check_not_owned  # noqa: PLC0415
    from mjx_khepera._src.files import require_writable  # noqa: PLC0415

    out = Path(out)
    if out.suffix == ".json":
        raise ConfigError(f"--out {out}: name the Markdown file (the JSON is written beside it, as {out.stem}.json)")
    for path in (out, out.with_suffix(".json")):
        check_not_owned(path, writer)
    require_writable(out.absolute().parent)


def invalid_reasons(summary) -> list[str]:
    """Why a run fails its validity checks: its recorded checks judged by the current rule (`reporting.validity`),
    so every run in a table is held to one rule; a summary of an earlier version that cannot be judged so keeps
    its own verdict. Empty for a valid run."""
    from mjx_khepera._src.config import ConfigError  # noqa: PLC0415
    from mjx_khepera._src.reporting.validity import validity  # noqa: PLC0415

    try:
        verdict = validity(summary)
    except (ConfigError, KeyError, TypeError, ValueError, ZeroDivisionError):
        verdict = summary.validity
    if verdict is None or verdict.valid:
        return []
    return [str(r) for r in verdict.reasons] or ["invalid"]


def guarded(
    runs: list[str],
    out: str | None,
    writer: str,
    body: Callable[[list[str], dict[str, str]], int],
    check_row: Callable[[str, dict], object],
) -> int:
    """Check the inputs and outputs, then run `body(kept, left_out)`; every fault one line: 2 a bad input, 1 a
    file-system fault, 130 interrupted. `check_row(folder, summary)` builds one run's rows, so a summary that lacks
    what the table needs is named before anything is written. A run that fails its validity checks is left out
    (`left_out`: folder -> why), named on stderr and in the table; then the exit code is 3, as for the run itself,
    and with every run left out nothing is written."""
    from mjx_khepera._src.config import ConfigError  # noqa: PLC0415

    def checked() -> int:
        twice = [r for i, r in enumerate(runs) if Path(r).resolve() in {Path(x).resolve() for x in runs[:i]}]
        if twice:
            raise ConfigError(f"{twice[0]}: given twice; each run is a row once")
        if out is not None:
            check_outputs(out, writer)
        left_out = {}
        for folder in runs:
            summary = settled_summary(folder)
            try:
                check_row(folder, summary)
            except ConfigError:
                raise  # already one line naming what is wrong
            except (KeyError, TypeError, ValueError, IndexError) as error:
                raise ConfigError(
                    f"{Path(folder) / 'summary.json'}: lacks what the table needs ({type(error).__name__}: "
                    f"{error}); was it written by another version?"
                ) from None
            reasons = invalid_reasons(summary)
            if reasons:
                left_out[folder] = "; ".join(reasons)
        kept = [folder for folder in runs if folder not in left_out]
        if not kept:
            why = "; ".join(f"{folder}: {reasons}" for folder, reasons in left_out.items())
            print(f"error: every run given failed its validity checks, so nothing was written ({why})", file=sys.stderr)
            return 3
        for folder, why in left_out.items():
            print(f"note: {folder}: left out of the table, the run failed its validity checks ({why})", file=sys.stderr)
        code = body(kept, left_out)
        return 3 if left_out and code == 0 else code

    return one_line_faults(checked, "nothing more was written")


def one_line_faults(
    body: Callable[[], int],
    interrupted: str,
    folder: str | Path | None = None,
    signals: bool = True,
    fix: Callable[[Exception], str] | None = None,
    where: Callable[[BaseException], str] | None = None,
    hint: Callable[[], str] | None = None,
) -> int:
    """`body()`'s exit code, every fault one line on stderr: 2 a bad input (ConfigError), 1 a file-system fault,
    130 interrupted by Ctrl-C and 143 by SIGTERM, which acts alike (`interrupted` says what is left). Where a failed
    overwrite of `folder` could not put its previous results back, the line says where they wait instead.
    `signals=False` for a body that handles its own stops (a campaign, a run); `fix(error)` adds to a bad input's
    line, `where(stop)` to an interruption's, and `hint()` (how to go on, as the folder is then) ends a fault's or
    an interruption's line in place of `interrupted`."""
    from mjx_khepera._src.config import ConfigError  # noqa: PLC0415
    from mjx_khepera._src.experiment.interrupt import stoppable  # noqa: PLC0415
    from mjx_khepera._src.experiment.outdir import left_aside  # noqa: PLC0415
    from mjx_khepera._src.files import describe  # noqa: PLC0415

    waiting = lambda: left_aside(folder) if folder is not None else None  # noqa: E731
    try:
        if not signals:
            return body()
        with stoppable():  # SIGTERM too: every `finally` runs (a folder's lock, an overwrite undone)
            return body()
    except ConfigError as error:
        print(f"error: {error}{fix(error) if fix else ''}", file=sys.stderr)
        return 2
    except OSError as error:  # a full disk, a missing permission: one line, the file named
        after = waiting() or (hint() if hint else None)
        print(f"error: {describe(error)}{'; ' + after if after else ''}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as stop:
        signum = getattr(stop, "signum", None) or signal.SIGINT
        what = "interrupted" if signum == signal.SIGINT else f"stopped by {signal.Signals(signum).name}"
        after = waiting() or (hint() if hint else interrupted)
        print(f"{what}{where(stop) if where else ''}: {after}", file=sys.stderr)
        return 128 + signum
