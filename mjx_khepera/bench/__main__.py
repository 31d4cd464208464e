"""python -m mjx_khepera.bench: the MJX rollout on the default JAX device against the CPU version (MuJoCo C on
all cores). Writes FILE.json, a Markdown table beside it (.md) and a plot (.png). A robot-step is one physics step
(cfg.sim.timestep) of one robot, sensing and control included. Measured, per batch size (episodes run at once):
- throughput (bench.throughput): MJX compile apart from run time, the run being the median of --reps steady-state
  calls of a whole episode of every world; the CPU version one call per batch ("scaled" where a shorter episode
  stands in for a long one);
- a generation of the paper's experiment, the pipeline's own, on both backends, and from it the wall time of one
  whole experiment (bench.generation);
- parity: the same episodes on both backends, noise off and on (bench.parity).
Settings come from the paper (config) and the flags; --quick is a tiny run for CI on 2 cores.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mjx_khepera.cpu.cores import MODES, available_cores


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m mjx_khepera.bench", description=__doc__.split("\n")[0])
    p.add_argument("--out", required=True, type=Path, help="JSON path; FILE.md and FILE.png are written beside it")
    p.add_argument("--quick", action="store_true", help="tiny sizes for CI (2 CPU cores, well under a minute)")
    p.add_argument("--batches", default="30,300,3000,30000", help="MJX batch sizes, comma separated")
    p.add_argument("--cpu-batches", default=None, help="CPU batch sizes (default: --batches)")
    p.add_argument("--episode-s", type=float, default=60.0, help="episode length (s), paper Table 1: 60")
    p.add_argument("--reps", type=int, default=3, help="steady-state MJX calls per batch (median)")
    p.add_argument("--cpu-threads", type=int, default=available_cores(), help="CPU workers (all cores)")
    p.add_argument("--cpu-mode", choices=("auto", *MODES), default="auto", help="cpu.sim.CpuSim; auto: fastest")
    p.add_argument("--cpu-min-chunk", type=int, default=None, help="fewest worlds per CPU worker (cpu.sim)")
    p.add_argument("--cpu-max-steps", type=float, default=3e7, help="physics steps per CPU row before scaling")
    p.add_argument("--cpu-ls-iterations", type=int, default=None, help="C line search (default: cpu.sim floor)")
    p.add_argument("--skip-cpu", action="store_true")
    p.add_argument("--behaviour", default="rf_localization", help="a registered task (mjx_khepera.tasks)")
    p.add_argument("--timestep", type=float, default=None, help="physics step (s); paper/Webots: 0.032")
    p.add_argument("--control-period", type=float, default=None, help="control period (s); Khepera: 0.064")
    p.add_argument("--solver-iterations", type=int, default=None)
    p.add_argument("--ls-iterations", type=int, default=None)
    p.add_argument("--unroll", type=int, default=None, help="lax.scan unroll of the control loop")
    p.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="EnvConfig override, e.g. sim.noise=false"
    )
    p.add_argument("--runs", type=int, default=10, help="repeats of the experiment (Table 1: 10)")
    p.add_argument("--members", type=int, default=30, help="population (Table 1: 30)")
    p.add_argument("--trials", type=int, default=1, help="episodes per member per generation")
    p.add_argument("--generations", type=int, default=100, help="Table 1: 100")
    p.add_argument("--paper-run", action="store_true", help="run the whole MJX experiment instead of estimating it")
    p.add_argument("--parity-episode-s", type=float, default=12.8)
    p.add_argument("--sequential-compile", action="store_true", help="compile one program at a time")
    p.add_argument("--variants", default="", help="extra MJX settings, 'name:key=v,key=v;...' (see NOTES.md)")
    p.add_argument("--variant-batches", default="300,30000")
    return p


def quick_args(args: argparse.Namespace) -> argparse.Namespace:
    """--quick: one MJX batch (each batch size is a compile), two CPU ones, short episodes, a tiny experiment
    whose batch reuses the MJX row's compiled evaluator; for CI on 2 cores."""
    quick = {"batches": "30", "cpu_batches": "30,60", "episode_s": 1.28, "reps": 1, "runs": 2, "members": 15}
    quick |= {"parity_episode_s": 1.28, "variants": "", "paper_run": False, "cpu_mode": "threads"}
    return argparse.Namespace(**(vars(args) | quick))


def check(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Every bad flag a one-line error (exit code 2) before anything is compiled or measured."""
    for flag in ("batches", "cpu_batches", "variant_batches"):
        text = getattr(args, flag)
        if text is None or (flag == "variant_batches" and not args.variants):
            continue
        try:
            sizes = [int(b) for b in text.split(",")]
        except ValueError:
            parser.error(f"--{flag.replace('_', '-')}: comma-separated whole numbers, got {text!r}")
        if not sizes or min(sizes) < 1:
            parser.error(f"--{flag.replace('_', '-')}: every batch must be >= 1, got {text!r}")
    for flag in ("reps", "runs", "members", "trials", "generations", "cpu_threads"):
        if getattr(args, flag) < 1:
            parser.error(f"--{flag.replace('_', '-')}: must be >= 1, got {getattr(args, flag)}")
    if not (args.episode_s > 0 and args.parity_episode_s > 0 and args.cpu_max_steps > 0):
        parser.error("--episode-s, --parity-episode-s and --cpu-max-steps must be positive")
    from mjx_khepera.files import unwritable_ancestor  # noqa: PLC0415

    blocked = unwritable_ancestor(args.out.absolute().parent)
    if blocked is not None:
        parser.error(f"--out {args.out}: {blocked} is not a writable folder")
    from mjx_khepera.bench.setup import env_config  # noqa: PLC0415 (after --help: JAX takes a moment)
    from mjx_khepera.config import ConfigError  # noqa: PLC0415
    from mjx_khepera.tasks import get  # noqa: PLC0415

    try:
        get(args.behaviour, "--behaviour")
        env_config(args)
    except ConfigError as error:
        parser.error(str(error))


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    check(parser, args)  # the flags as given: --quick replaces some, but a bad one is still an error
    if args.quick:
        args = quick_args(args)
    from mjx_khepera.bench.runner import run, write  # noqa: PLC0415 (after the flags: JAX takes a moment)

    result = run(args)
    write(result, args.out)
    print(f"wrote {args.out}, {args.out.with_suffix('.md')}, {args.out.with_suffix('.png')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
