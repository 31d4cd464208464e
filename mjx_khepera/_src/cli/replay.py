"""mjx-khepera replay RUN_DIR: a finished run's controllers reloaded from its genomes.npz and tested
again as the pipeline tested them (the same key, so the same episodes), their paths drawn, and with --gif the
fittest controller's first test episode animated. Writes into --out (default RUN_DIR/replay): replay.json (the
tests' tables, as summary.json holds them), the paths' PNGs, and fittest.gif; --overwrite replaces an earlier
replay there (only the files it wrote). Exit codes: 0 done, 1 a file-system fault, 2 a bad input, 130
interrupted."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from mjx_khepera._src.cli import hooks


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mjx-khepera replay", description=__doc__, formatter_class=argparse.ArgumentDefaultsHelpFormatter
    )
    parser.add_argument("run", type=Path, help="a run's folder (config.json, summary.json, genomes.npz)")
    parser.add_argument("--out", type=Path, help="where to write (none: RUN_DIR/replay)")
    parser.add_argument(
        "--overwrite", action="store_true", help="replace an earlier replay in --out (only the files it wrote)"
    )
    parser.add_argument("--gif", action="store_true", help="animate the fittest controller's first test episode")
    parser.add_argument(
        "--frames", type=int, default=40,
        help="the GIF's frames at most, evenly spaced over the episode's recorded poses (one every "
        "output.record_every control steps: at the 32 ms period a 6.4 s episode holds 26, a 60 s one 235)",
    )  # fmt: skip
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    parser.add_argument(
        "--no-cache", action="store_true", help="do not keep compiled programs on disk (see MJX_KHEPERA_CACHE)"
    )
    return parser


@hooks.command
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    hooks.install()
    if args.frames < 1:
        print(f"error: --frames: must be >= 1, got {args.frames}", file=sys.stderr)
        return 2
    out = args.out or args.run / "replay"
    from mjx_khepera._src.cli.summaries import one_line_faults  # noqa: PLC0415 (after --help: JAX takes a moment)

    def body() -> int:
        if not args.no_cache:  # the run's tests compiled the same programs: load them
            from mjx_khepera._src.compile_cache import enable_compilation_cache  # noqa: PLC0415

            enable_compilation_cache()
        hooks.say_device()
        replayed = _guarded(args, out)
        print(f"replayed into {out}: {', '.join(sorted(p.name for p in replayed))}")
        return 0

    return one_line_faults(body, f"{out} holds what it held before", folder=out)


def _guarded(args: argparse.Namespace, out: Path) -> list[Path]:
    """The replay inside its own folder's lock: an earlier replay is replaced only with --overwrite (and only once
    this one has finished), a folder of anything else never. Both folders are settled first: a run still being
    written is named as such, and what a killed replay set aside is put back before anything is judged."""
    from mjx_khepera._src.config import ConfigError  # noqa: PLC0415
    from mjx_khepera._src.experiment import outdir  # noqa: PLC0415
    from mjx_khepera._src.experiment.progress import Progress  # noqa: PLC0415
    from mjx_khepera._src.reporting.result_files import run_identity  # noqa: PLC0415

    for folder in (args.run, out):
        for note in outdir.settle(folder):
            print(f"note: {folder}: {note}", file=sys.stderr)
    missing = [name for name in ("config.json", "summary.json", "genomes.npz") if not (args.run / name).is_file()]
    if missing:
        raise ConfigError(f"{args.run} is not a finished run's folder (no {', '.join(missing)})")
    marker = outdir.check_folder(out, outdir.REPLAY)
    if marker is None and out.is_dir() and any(out.iterdir()):
        raise ConfigError(f"--out {out}: not empty, and not a replay's folder (no {outdir.MARKER}); choose another")
    earlier = [f for f in (marker or {}).get("files", []) if (out / f).exists()]
    if earlier and not args.overwrite:
        raise ConfigError(f"--out {out}: holds a replay already; pass --overwrite to replace it, or choose another")
    run_lock = outdir.Lock(args.run)  # the run folder's one writer while the replay lasts: no --overwrite under it
    if os.access(args.run, os.W_OK):  # a folder nobody can write (committed results, read-only) needs no lock
        run_lock.acquire(outdir.REPLAY)
    try:
        progress = Progress(0, not args.quiet)
        progress.phase(f"loading {args.run}")
        replayed = run_identity(args.run)
        loaded = _load(args.run)  # before --out is made: a run that cannot be replayed leaves nothing behind
        with outdir.hold(out, outdir.REPLAY, marker) as held:
            if args.overwrite:
                held.marker = outdir.set_aside(out, held.marker)
            return _replay(args.run, out, args.gif, args.frames, progress, replayed, loaded)
    finally:
        run_lock.release()


MISSING = object()  # a setting one of two configs lacks


def _load(run: Path):
    """The run's config, summary and controllers, or a ConfigError naming the file that is corrupt."""
    import zipfile  # noqa: PLC0415

    from mjx_khepera._src.config import ConfigError, to_dict, with_defaults  # noqa: PLC0415
    from mjx_khepera._src.evolution.checkpoint import flat_settings  # noqa: PLC0415
    from mjx_khepera._src.experiment import check, retest  # noqa: PLC0415
    from mjx_khepera._src.files import json_fault, load_json, npz_fault  # noqa: PLC0415
    from mjx_khepera._src.reporting.result_files import read_summary  # noqa: PLC0415
    from mjx_khepera._src.tasks import task_of  # noqa: PLC0415

    try:
        config = load_json(run / "config.json")
    except ValueError as error:
        raise ConfigError(f"{run / 'config.json'}: {json_fault(error)}") from None
    if not isinstance(config, dict):
        raise ConfigError(f"{run / 'config.json'}: not a run's config.json")
    summary = read_summary(run / "summary.json")
    try:
        cfg = check(with_defaults(config))
    except ConfigError as error:
        raise ConfigError(f"{run / 'config.json'}: {error}") from None
    ran, edited = flat_settings(to_dict(check(summary.config))), flat_settings(to_dict(cfg))
    disagree = sorted(k for k in ran.keys() | edited.keys() if ran.get(k, MISSING) != edited.get(k, MISSING))
    if disagree:
        raise ConfigError(f"{run}: config.json and summary.json disagree on {', '.join(disagree[:3])}: the folder "
                          "was edited since its run; replay needs the config the run ran")  # fmt: skip
    try:
        final = retest.load_final(run / "genomes.npz")
        tested = retest.fittest_first(retest.load_controllers(run / "genomes.npz", cfg.evaluation.test_controllers))
    except (zipfile.BadZipFile, EOFError, KeyError, ValueError, OSError) as error:
        raise ConfigError(f"{run / 'genomes.npz'}: {npz_fault(error)}") from None
    sizes = (task_of(cfg.env).num_inputs, cfg.env.controller.num_hidden)
    if tuple(final[0].w_in.shape[-2:]) != sizes:
        raise ConfigError(f"{run / 'genomes.npz'}: networks of {tuple(final[0].w_in.shape[-2:])} (inputs, hidden "
                          f"units), not the config's {sizes}: not this run's genomes")  # fmt: skip
    return cfg, summary, final, tested


def _replay(run: Path, out: Path, gif: bool, frames: int, progress, replayed: dict, loaded: tuple) -> list[Path]:
    """The run's final members tested again (`loaded`: `_load`'s, of the run `replayed` identifies), its files
    written into `out`."""
    from mjx_khepera._src.config import ConfigError  # noqa: PLC0415
    from mjx_khepera._src.experiment import retest  # noqa: PLC0415
    from mjx_khepera._src.reporting.report import write_plots  # noqa: PLC0415
    from mjx_khepera._src.reporting.result_files import run_identity, write_results  # noqa: PLC0415

    cfg, summary, final, tested = loaded
    progress.phase(f"testing {final[1].shape[0] * final[1].shape[1]} final members again (compiling the tests first)")
    again = retest.replay(cfg, *final)
    progress.phase("drawing the paths")
    out.mkdir(parents=True, exist_ok=True)
    if run_identity(run)["summary_sha256"] != replayed["summary_sha256"]:
        raise ConfigError(f"{run}: holds another run than the one replayed (its summary.json changed); replay it again")
    write_results(out / "replay.json", again.results, replayed)
    write_plots(out, summary, again.paths.fittest(cfg.evaluation.num_trajectories))  # the run's own figures
    if gif:  # the paths come fittest first, as `tested` is sorted
        period = cfg.output.record_every * cfg.env.sim.control_period
        path = again.paths.tests.paths[0]
        shown = min(frames, len(path))
        why = f": its episode recorded {len(path)} poses" if shown < frames else ""
        progress.phase(f"animating the fittest controller ({shown} frames{why})")
        title = f"fittest: run {tested.run[0] + 1}, {tested.hidden[0]} hidden units"
        retest.animate(cfg.env, again.paths.tests.world, path, out / "fittest.gif", period, frames=frames, title=title)
    return [p for p in out.iterdir() if not p.name.startswith(".")]


if __name__ == "__main__":
    sys.exit(main())
