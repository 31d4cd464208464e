"""mjx-khepera bench: robot-steps per second of the same episodes on three backends, batch by batch.

- MJX: the JAX rollout (episode.rollout) on JAX's default device (a GPU where there is one);
- XLA:CPU: the same JAX program on the host's CPU, its batch split over one XLA:CPU device per core;
- C twin: mjx_khepera._src.cpu, MuJoCo C with the sensors and network in numpy, one worker per core.

A robot-step is one physics step (cfg.sim.timestep) of one robot, sensing and control included. Per batch (episodes
run at once): the compile, timed apart from the run, and the median of --reps steady-state calls of a whole episode
of every world (the C twin: one call; "scaled" where a shorter episode stands in for a long one); then MJX's rate
over each CPU row and over the best of them, and where MJX overtakes the best CPU row. Also measured: one
generation of the paper's experiment on MJX and with the C twin's rollout, the wall time of a whole experiment
from it, and parity (the same episodes on MJX and the C twin, noise off and on).

Prints one line per measurement, then the table; with --out FILE.json also writes FILE.json, the table beside it
(FILE.md) and a plot (FILE.png).
The defaults are the paper's settings (Table 1) in the robustness arena; --quick is a tiny run for CI (about a
minute on 2 CPU cores). Without a GPU, the full run takes hours: use --quick or smaller --batches.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from mjx_khepera._src.bench import MAX_BATCH
from mjx_khepera._src.cli import hooks
from mjx_khepera._src.cpu.cores import MODES, available_cores


class _HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """The description as written; every option's default after its help, unless the help already says it."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        shown = action.default not in (None, False, argparse.SUPPRESS) and action.option_strings
        return f"{text} (default: %(default)s)" if shown and "default" not in text else text


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="mjx-khepera bench", description=__doc__, formatter_class=_HelpFormatter)
    cores = available_cores()
    p.add_argument(
        "--out", type=Path, help="the JSON file to write; FILE.md and FILE.png go beside it (none: print the table)"
    )
    p.add_argument("--overwrite", action="store_true", help="replace FILE (and FILE.md, FILE.png) if it exists")
    p.add_argument("--quick", action="store_true", help="tiny sizes for CI: about a minute on 2 CPU cores")
    rows = p.add_argument_group("batches and episodes")
    rows.add_argument("--batches", default="300,3000,30000,100000", help="MJX batch sizes, comma separated")
    rows.add_argument("--cpu-batches", default="300,3000,30000", help="XLA:CPU and C twin batch sizes")
    rows.add_argument("--episode-s", type=float, default=60.0, help="episode length (s); the paper's Table 1: 60")
    rows.add_argument("--reps", type=int, default=3, help="steady-state calls per JAX row (their median is the run)")
    rows.add_argument(
        "--cpu-max-steps", type=float, default=3e7,
        help="robot-steps per CPU call above which a shorter episode (whole control periods) stands in, scaled",
    )  # fmt: skip
    xla = p.add_argument_group("XLA:CPU rows (the JAX program on the host's cores)")
    xla.add_argument("--xla-cpu-devices", type=int, default=cores, help="XLA:CPU devices, one per core")
    xla.add_argument("--skip-xla-cpu", action="store_true", help="no XLA:CPU rows")
    twin = p.add_argument_group("C twin rows (mjx_khepera._src.cpu: MuJoCo C and numpy)")
    twin.add_argument("--cpu-threads", type=int, default=cores, help="C twin workers (every core this process may use)")
    twin.add_argument(
        "--cpu-mode", choices=("auto", *MODES), default="auto",
        help="worker processes, Python threads, or numpy on one thread with MuJoCo's C pool (cpu.sim.CpuSim); "
        "auto: the fastest on a 4 s episode",
    )  # fmt: skip
    twin.add_argument("--cpu-min-chunk", type=int, help="fewest worlds per worker (default: cpu.sim.MIN_CHUNK[mode])")
    twin.add_argument(
        "--cpu-ls-iterations", type=int, help="MuJoCo C's line search (default: cpu.sim.MIN_C_LS_ITERATIONS floor)"
    )
    twin.add_argument("--skip-cpu", action="store_true", help="no C twin rows, and so no parity")
    world = p.add_argument_group("the world (defaults: the paper's)")
    world.add_argument("--behaviour", default="rf_localization", help="a registered task (mjx_khepera._src.tasks)")
    world.add_argument("--timestep", type=float, help="physics step (s) (default: 0.032, the paper's Webots step)")
    world.add_argument("--control-period", type=float, help="control period (s) (default: 0.032, one physics step)")
    world.add_argument("--solver-iterations", type=int, help="MuJoCo Newton iterations (default: the config's, 1)")
    world.add_argument("--ls-iterations", type=int, help="MJX line-search iterations (default: the config's, 1)")
    world.add_argument("--unroll", type=int, help="lax.scan unroll of the control loop (default: the config's, 1)")
    world.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE",
        help="an EnvConfig override, e.g. sim.noise=false (repeatable)",
    )  # fmt: skip
    exp = p.add_argument_group("the experiment timed generation by generation (the paper's Table 1)")
    exp.add_argument("--runs", type=int, default=10, help="repeats of the experiment")
    exp.add_argument("--members", type=int, default=30, help="population")
    exp.add_argument("--trials", type=int, default=1, help="episodes per member per generation")
    exp.add_argument("--generations", type=int, default=100, help="generations")
    exp.add_argument("--paper-run", action="store_true", help="run the whole MJX experiment instead of estimating it")
    other = p.add_argument_group("parity, compiles and variants")
    other.add_argument("--parity-episode-s", type=float, default=12.8, help="episode length of the parity check (s)")
    other.add_argument(
        "--sequential-compile", action="store_true", help="compile one program at a time (default: concurrently)"
    )
    other.add_argument(
        "--variants", default="",
        help="extra MJX settings, 'name:key=v,key=v;...' (EnvConfig keys, or opt.NAME for MjOption; NOTES.md)",
    )  # fmt: skip
    other.add_argument("--variant-batches", default="300,30000", help="batches of each --variants entry")
    return p


def quick_args(args: argparse.Namespace, parser: argparse.ArgumentParser) -> argparse.Namespace:
    """--quick: one JAX batch of each backend (each batch size is a compile), two C twin ones, short episodes, a
    tiny experiment whose batch reuses the MJX row's compiled evaluator; for CI on 2 cores. A flag given that it
    replaces is named on stderr."""
    quick = {"batches": "30", "cpu_batches": "30,60", "xla_cpu_batches": "30", "episode_s": 1.28, "reps": 1}
    quick |= {"runs": 2, "members": 15, "parity_episode_s": 1.28, "variants": "", "paper_run": False}
    given = [k for k in quick if k in vars(args) and getattr(args, k) != parser.get_default(k)]
    if given:
        words = ", ".join(f"--{k.replace('_', '-')} {getattr(args, k)!r} -> {quick[k]!r}" for k in given)
        print(f"--quick replaces {words}", file=sys.stderr)
    return argparse.Namespace(**(vars(args) | quick | {"cpu_mode": "threads"}))


def check_flags(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Every bad flag a one-line error (exit code 2) before anything is compiled or measured."""
    for flag in ("batches", "cpu_batches", "variant_batches"):
        text = getattr(args, flag)
        if flag == "variant_batches" and not args.variants:
            continue
        try:
            sizes = [int(b) for b in text.split(",")]
        except ValueError:
            parser.error(f"--{flag.replace('_', '-')}: comma-separated whole numbers, got {text!r}")
        if not sizes or min(sizes) < 1 or max(sizes) > MAX_BATCH:
            parser.error(f"--{flag.replace('_', '-')}: every batch must be in [1, {MAX_BATCH}], got {text!r}")
    for flag in ("reps", "runs", "members", "trials", "generations", "cpu_threads", "xla_cpu_devices"):
        if getattr(args, flag) < 1:
            parser.error(f"--{flag.replace('_', '-')}: must be >= 1, got {getattr(args, flag)}")
    if not (args.episode_s > 0 and args.parity_episode_s > 0 and args.cpu_max_steps > 0):
        parser.error("--episode-s, --parity-episode-s and --cpu-max-steps must be positive")
    if args.out is not None:
        check_out(parser, args)
    from mjx_khepera._src.bench.setup import env_config  # noqa: PLC0415 (after --help: JAX takes a moment)
    from mjx_khepera._src.config import ConfigError  # noqa: PLC0415
    from mjx_khepera._src.tasks import get  # noqa: PLC0415

    try:
        get(args.behaviour, "--behaviour")
        env_config(args)
    except ConfigError as error:
        parser.error(str(error))


def check_out(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """--out, and the files beside it, can be written by this command."""
    from mjx_khepera._src.files import unwritable_ancestor  # noqa: PLC0415

    blocked = unwritable_ancestor(args.out.absolute().parent)
    if blocked is not None:
        parser.error(f"--out {args.out}: {blocked} is not a writable folder")
    from mjx_khepera._src.config import ConfigError  # noqa: PLC0415
    from mjx_khepera._src.experiment.outdir import check_not_owned  # noqa: PLC0415

    try:  # never into files another command owns (a run's summary.json), --overwrite or not
        for suffix in (".json", ".md", ".png"):
            check_not_owned(args.out.with_suffix(suffix), "mjx-khepera bench")
    except ConfigError as error:
        parser.error(str(error))
    if args.out.exists() and not args.overwrite:
        parser.error(f"--out {args.out}: exists; pass --overwrite to replace it")


def host_devices(count: int) -> None:
    """One XLA:CPU device per core for the XLA:CPU rows: XLA reads the flag when JAX first starts a backend, so
    this must come before any JAX computation (a process that has already started one keeps its devices; the
    rows record how many they had)."""
    flag = "--xla_force_host_platform_device_count"
    if count > 1 and flag not in os.environ.get("XLA_FLAGS", ""):
        os.environ["XLA_FLAGS"] = f"{os.environ.get('XLA_FLAGS', '')} {flag}={count}".strip()


@hooks.command
def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    hooks.install()
    args.xla_cpu_batches = None if args.skip_xla_cpu else args.cpu_batches
    check_flags(parser, args)  # the flags as given: --quick replaces some, but a bad one is still an error
    if args.quick:
        args = quick_args(args, parser)
        args.xla_cpu_batches = None if args.skip_xla_cpu else args.xla_cpu_batches
    if args.xla_cpu_batches:
        host_devices(args.xla_cpu_devices)
    from mjx_khepera._src.bench.measure import cpu_only_notice, markdown, run, write  # noqa: PLC0415 (JAX: a moment)
    from mjx_khepera._src.bench.setup import env_config  # noqa: PLC0415
    from mjx_khepera._src.bench.throughput import check_variants  # noqa: PLC0415
    from mjx_khepera._src.config import ConfigError  # noqa: PLC0415

    try:
        check_variants(env_config(args), args)
    except ConfigError as error:
        parser.error(str(error))
    hooks.say_device()
    notice = cpu_only_notice(args)
    if notice:
        print(notice, file=sys.stderr, flush=True)
    result = run(args)
    if args.out is None:
        print(markdown(result))
        return 0
    write(result, args.out)
    print(f"wrote {args.out}, {args.out.with_suffix('.md')}, {args.out.with_suffix('.png')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
