"""mjx-khepera run: one experiment of the paper from a YAML config, results in a folder.

With no arguments it runs the embedded default, RF-localization at the paper's settings (Table 1: 10 repeats x 100
generations x 30 members x 60 s, crossover 0.7, mutation 0.01, 15 hidden units, noise on), then the tests and
robustness tests of Sections VII-VIII, into a fresh folder runs/NAME-YYYYmmdd-HHMMSS. configs/smoke.yaml is the
same pipeline, tiny. Exit codes: 0 done, 1 a fault of the file system (a full disk, a missing permission: one line
naming the file) or of the hosts (a coordinator that never answers), 2 a bad input (one line naming what to fix, and
the command that works where a flag would), 3 the run finished but is invalid (summary.json's validity says why), 130
interrupted by Ctrl-C and 143 by SIGTERM (either finishes the generation in hand and writes a checkpoint; the line
says the command that continues).
"""

from __future__ import annotations

import argparse
import os
import shlex
import signal
import socket
import sys
import time

from mjx_khepera._src.cli import hooks
from mjx_khepera._src.compile_cache import enable_compilation_cache
from mjx_khepera._src.config import ConfigError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mjx-khepera run",
        description="Evolve Khepera controllers with PDE-EMO (Chin & Teo 2008), test them, and write summary.json, "
        "generations.csv, genomes.npz, report.md and plots into a folder.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument(
        "--config",
        help="YAML experiment config (configs/*.yaml); none: the embedded RF-localization experiment at the "
        "paper's settings",
    )
    parser.add_argument("--out", help="output folder; none: a fresh runs/NAME-YYYYmmdd-HHMMSS (git-ignored)")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a config value, e.g. --set optimiser.generations=20 (repeatable); a section given whole, "
        "e.g. --set 'optimiser.params={}', replaces it, its other keys at their defaults",
    )
    parser.add_argument("--resume", action="store_true", help="continue the interrupted run in --out")
    parser.add_argument("--overwrite", action="store_true", help="replace the results already in --out")
    parser.add_argument(
        "--devices",
        type=int,
        help="local devices to split the batch across (none: the config's 'devices', 0 = all); results do not "
        "depend on it",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress line")
    parser.add_argument(
        "--no-cache", action="store_true", help="do not keep compiled programs on disk (see MJX_KHEPERA_CACHE)"
    )
    parser.add_argument(
        "--coordinator",
        metavar="HOST:PORT",
        help="multi-host: jax.distributed coordinator (run the same command on every host with its own --process-id)",
    )
    parser.add_argument("--num-processes", type=int, help="multi-host: number of processes (hosts)")
    parser.add_argument("--process-id", type=int, help="multi-host: this process's index")
    parser.add_argument(
        "--coordinator-timeout",
        type=float,
        default=300.0,
        metavar="SECONDS",
        help="multi-host: how long to wait for the coordinator and every process to join",
    )
    return parser


def check_hosts(args: argparse.Namespace) -> None:
    """The multi-host flags together, before JAX is touched: a coordinator needs a HOST:PORT, a process count
    and this process's index in range; the count and index mean nothing without one."""
    if not args.coordinator:
        given = [flag for flag, value in (("--num-processes", args.num_processes), ("--process-id", args.process_id))
                 if value is not None]  # fmt: skip
        if given:
            raise ConfigError(f"{' and '.join(given)}: only with --coordinator HOST:PORT (a multi-host run)")
        return
    host, _, port = args.coordinator.rpartition(":")
    if not host or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise ConfigError(f"--coordinator {args.coordinator!r}: expected HOST:PORT, the port a number in [1, 65535]")
    if args.num_processes is None or args.num_processes < 1:
        raise ConfigError(f"--num-processes: with --coordinator, a number of processes >= 1, got {args.num_processes}")
    if args.process_id is None or not 0 <= args.process_id < args.num_processes:
        raise ConfigError(
            f"--process-id: with --coordinator, this process's index in [0, {args.num_processes - 1}], "
            f"got {args.process_id}"
        )
    if not 1 <= args.coordinator_timeout < float("inf"):
        raise ConfigError(f"--coordinator-timeout: at least 1 s, got {args.coordinator_timeout}")
    try:
        socket.getaddrinfo(host.strip("[]"), int(port))
    except (socket.gaierror, UnicodeError):
        raise ConfigError(f"--coordinator {args.coordinator}: the host {host!r} is not known here") from None


def join_hosts(args: argparse.Namespace) -> None:
    """jax.distributed.initialize, within --coordinator-timeout: JAX itself aborts the process when its own
    timeout passes (no exception to catch), so a watchdog says why in one line first and exits with code 1."""
    import threading  # noqa: PLC0415

    import jax  # noqa: PLC0415

    joined, seconds = threading.Event(), args.coordinator_timeout
    waiting = (f"the coordinator {args.coordinator} did not answer" if args.process_id else
               f"not every one of the {args.num_processes} processes joined {args.coordinator}")  # fmt: skip

    def watchdog() -> None:
        if not joined.wait(seconds):
            advice = "start process 0 on the host named, and every process with the same --coordinator"
            print(f"error: --coordinator: {waiting} within {seconds:g} s (--coordinator-timeout); {advice}",
                  file=sys.stderr)  # fmt: skip
            exit_now(1)

    threading.Thread(target=watchdog, name="coordinator-watchdog", daemon=True).start()
    try:
        jax.distributed.initialize(
            args.coordinator, args.num_processes, args.process_id, initialization_timeout=int(seconds) + 60
        )
    except (RuntimeError, ValueError) as error:
        raise ConfigError(f"--coordinator {args.coordinator}: {' '.join(str(error).split())[:300]}") from None
    finally:
        joined.set()


@hooks.command
def main(argv: list[str] | None = None) -> int:
    owned = argv is None  # the process's own command line: its signals are this command's until it exits
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)
    hooks.install()
    from mjx_khepera._src.experiment.interrupt import SIGNALS  # noqa: PLC0415 (after --help: it imports JAX)

    previous = {s: signal.getsignal(s) for s in SIGNALS}
    for s in SIGNALS[1:]:  # SIGTERM, SIGHUP, SIGQUIT: every `finally` runs, the lock released, an overwrite undone
        signal.signal(s, _as_ctrl_c)
    try:
        return _answer(args, argv)
    finally:
        if not owned:
            for s, handler in previous.items():
                signal.signal(s, handler)


def _as_ctrl_c(signum, frame):
    stop = KeyboardInterrupt(signal.Signals(signum).name)
    stop.signum = signum
    raise stop


def _answer(args: argparse.Namespace, argv: list[str]) -> int:
    """The run's exit code, every fault one line (`summaries.one_line_faults`, which names how to go on): 2 a bad
    input, 1 a fault of the file system (or of the hosts), 130 Ctrl-C, 143 SIGTERM (128 + the signal)."""
    from mjx_khepera._src.cli.summaries import one_line_faults  # noqa: PLC0415

    return one_line_faults(
        lambda: _run(args, argv),
        "nothing more was written",
        signals=False,  # main's handlers turn the signals into KeyboardInterrupt
        fix=lambda error: _fix(error, args, argv),
        where=lambda stop: "" if args.overwrite else _where(stop),
        hint=lambda: _resume_hint(args, argv),
    )


def _when_finished(out: str) -> None:
    """From here on a signal only says that the run is complete, and ends the process (the atexit hooks of JAX
    included, which a signal would otherwise interrupt with a traceback)."""

    def finished(signum, frame):
        name = "Ctrl-C" if signum == signal.SIGINT else signal.Signals(signum).name
        print(f"\n{name}: the run had finished; {out} holds its complete results", file=sys.stderr)
        exit_now(128 + signum)

    from mjx_khepera._src.experiment.interrupt import SIGNALS  # noqa: PLC0415

    for s in SIGNALS:
        signal.signal(s, finished)


def _run(args: argparse.Namespace, argv: list[str]) -> int:
    check_hosts(args)
    if args.coordinator:  # before any JAX computation: every host's devices join one mesh
        join_hosts(args)
    from mjx_khepera._src.experiment import load_experiment  # after --help: importing JAX takes a moment

    if not args.no_cache:
        enable_compilation_cache()
    overrides = args.set + ([f"devices={args.devices}"] if args.devices is not None else [])
    cfg = load_experiment(args.config, overrides)
    if args.out is not None and not str(args.out).strip():
        raise ConfigError("--out: empty; name a folder (or leave --out out for a fresh one under runs/)")
    if args.out is None:
        if args.resume:
            raise ConfigError("--resume: name the run's folder with --out")
        args.out = _default_out(cfg.name)
    hooks.say_device()
    if args.config is None:
        print(f"note: no --config: {PAPER_RUN}", file=sys.stderr)
    from mjx_khepera._src.experiment.pipeline import run_experiment

    # cache=False: the cache was turned on above (before the config loads), unless --no-cache
    summary = run_experiment(
        cfg, args.out, resume=args.resume, progress=not args.quiet, overwrite=args.overwrite, cache=False
    )
    _when_finished(args.out)
    rate = summary.tests.average.success_rate
    print(
        f"done: {args.out}/summary.json, report.md; test success "
        f"{'n/a' if rate is None else f'{rate:.1f}%'}, global front hidden units "
        f"{[g.hidden for g in summary.evolution.global_front]}{_short_run(cfg.optimiser.generations)}"
    )
    if summary.validity is not None and not summary.validity.valid:
        print("INVALID RUN: " + "; ".join(summary.validity.reasons), file=sys.stderr)
        return 3
    return 0


RUNS = "runs"  # where runs go without --out
PAPER_RUN = (  # as measured (README's first screen), before PDE's acceptance, which adds up to five evaluations
    "the paper's RF-localization experiment at its full settings: hours on 2 CPU cores, a few minutes on one GPU; "
    "--config configs/smoke.yaml tries the whole pipeline in under a minute"
)


def _short_run(generations: int) -> str:
    """A caveat for a run too short to evolve the behaviour (a smoke run): its success rate means nothing."""
    from mjx_khepera._src.reporting.report import SHORT_RUN  # noqa: PLC0415

    if generations >= SHORT_RUN:
        return ""
    return f" ({generations} generations check the pipeline, not the science: the paper runs 100)"


def _default_out(name: str) -> str:
    """runs/NAME-YYYYmmdd-HHMMSS, which must stay inside runs/ (config.name is validated as one plain name)."""
    from pathlib import Path  # noqa: PLC0415

    out = f"{RUNS}/{name}-{time.strftime('%Y%m%d-%H%M%S')}"
    if Path(out).resolve().parent != Path(RUNS).resolve():
        raise ConfigError(f"config.name: {name!r} would put the run outside {RUNS}/; use letters, digits, - _ .")
    return out


def command(args: argparse.Namespace, argv: list[str], flag: str) -> str:
    """This command line again, with --out spelled out and `flag` (--resume, --overwrite or "") in place of
    either."""
    kept = [a for a in argv if a not in ("--resume", "--overwrite")]
    if args.out is not None and "--out" not in kept and not any(a.startswith("--out=") for a in kept):
        kept += ["--out", str(args.out)]
    return shlex.join(["mjx-khepera", "run", *kept, *([flag] if flag else [])])  # the form the README teaches


def _fix(error: ConfigError, args: argparse.Namespace, argv: list[str]) -> str:
    fix = getattr(error, "fix", None)
    if fix is None:
        return ""
    return f"; run: {command(args, argv, fix)}"


def _resume_hint(args: argparse.Namespace, argv: list[str]) -> str:
    """What the folder holds after a failure, and the command that goes on from there (never one that loses a
    result: an overwrite's previous results are put back before this is said)."""
    from pathlib import Path  # noqa: PLC0415

    from mjx_khepera._src.experiment import outdir  # noqa: PLC0415

    if args.out is None or not Path(args.out).is_dir():
        return "nothing was written"
    waiting = outdir.left_aside(args.out)
    if waiting:
        return waiting
    held = set(outdir.results_in(args.out))
    if args.overwrite and held - {"config.json"}:
        return f"{args.out} holds what it held before; replace it again with: {command(args, argv, '--overwrite')}"
    if outdir.CHECKPOINT in held:
        return f"continue with: {command(args, argv, '--resume')}"
    return f"no generation was kept; start again with: {command(args, argv, '')}"


def _where(stop: KeyboardInterrupt) -> str:
    generation, total = getattr(stop, "generation", None), getattr(stop, "total", None)
    return "" if generation is None else f" after generation {generation} of {total} (checkpoint written)"


def exit_now(code: int) -> None:
    """Exit with `code`. After a failure or an interrupt, at once: a test program may still be compiling in its
    background thread, and tearing the interpreter down under it aborts the process (losing the exit code and
    the one line printed). Every file is complete by then (atomic writes) and the folder's lock released."""
    if code in (0, 3):
        sys.exit(code)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    exit_now(main())
