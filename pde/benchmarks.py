"""Run PDE, our NSGA-II or pymoo's NSGA2 on a ZDT problem and write the final front and its hypervolume as JSON.

    python -m pde.benchmarks --problem zdt1 --generations 250 --population 100 --seed 0 --json out.json
    python -m pde.benchmarks --algorithm nsga2 --runs 5 --json nsga2.json
    python -m pde.benchmarks --algorithm pymoo_nsga2 --runs 5 --json pymoo.json   # needs the pymoo extra

Every algorithm spends the same evaluations: its initial population, then `--population` a generation.
Independent runs (`--runs R`, the paper's repeats) go as one vmapped batch (pymoo's: one after another, seeds
--seed, --seed + 1, ...); the written front is the global front of their union, and `per_run_hypervolume`
gives the runs' mean, standard deviation, min and max. A progress line goes to stderr every `--progress-every`
generations (pymoo: every run). The JSON is written atomically (a temporary file in the same folder, then a
rename).
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
from collections.abc import Sequence

import numpy as np

PARAM_FIELDS = ("crossover_rate", "mutation_rate", "max_parent_fraction", "min_hidden", "parent_selection")  # PDEParams
NSGA2_FIELDS = ("crossover_prob", "crossover_eta", "crossover_var_prob", "mutation_prob", "mutation_eta", "tournament")
ALGORITHMS = ("pde", "nsga2", "pymoo_nsga2")
PROBLEM_NAMES = ("zdt1", "zdt2", "zdt3")  # pde.problems.PROBLEMS


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="mjx-khepera zdt", description=__doc__.split("\n")[0])
    parser.add_argument("--problem", choices=PROBLEM_NAMES, default="zdt1")
    parser.add_argument(
        "--algorithm",
        choices=ALGORITHMS,
        default="pde",
        help="pde: the elitist PDE-EMO; nsga2: our JAX NSGA-II (pde.baselines.nsga2); pymoo_nsga2: pymoo's NSGA2 "
        "with its defaults (the pymoo extra). Default: pde",
    )
    parser.add_argument("--generations", type=int, default=250)
    parser.add_argument("--population", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--runs",
        type=int,
        default=1,
        help="independent runs (ours vmapped; pymoo's one after another, seeds --seed, ...)",
    )
    parser.add_argument("--num-variables", type=int, default=None, help="default: the problem's (30)")
    parser.add_argument("--reference", type=float, nargs=2, default=(1.1, 1.1))
    parser.add_argument("--progress-every", type=int, default=25)
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help=f"override a PDEParams field ({', '.join(PARAM_FIELDS)}) or, with --algorithm nsga2, an "
        f"NSGA2Params field ({', '.join(NSGA2_FIELDS)}, ...)",
    )
    parser.add_argument("--json", required=True, help="output file")
    return parser


def check_flags(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Every bad input a one-line error (exit code 2) before anything is compiled."""
    for name, low in (("population", 3), ("generations", 1), ("runs", 1), ("progress_every", 1)):
        if getattr(args, name) < low:
            parser.error(f"--{name.replace('_', '-')}: must be >= {low}, got {getattr(args, name)}")
    if args.num_variables is not None and args.num_variables < 1:
        parser.error(f"--num-variables: must be >= 1, got {args.num_variables}")
    if not all(np.isfinite(args.reference)):
        parser.error(f"--reference: two finite numbers, got {args.reference}")
    if args.algorithm == "pymoo_nsga2" and importlib.util.find_spec("pymoo") is None:
        parser.error("--algorithm pymoo_nsga2: pymoo is not installed (pip install -e '.[pymoo]')")
    folder = os.path.dirname(os.path.abspath(args.json))
    if not os.path.isdir(folder) or not os.access(folder, os.W_OK):
        parser.error(f"--json {args.json}: {folder} is not a writable folder")


def main(argv: Sequence[str] | None = None) -> dict:
    """Parse `argv` (every bad flag a one-line error, exit code 2), run, write the JSON and return what was
    written. The work's imports (JAX) wait until the flags are checked, so --help is instant."""
    parser = build_parser()
    args = parser.parse_args(argv)
    check_flags(parser, args)
    import jax  # noqa: PLC0415 (after the flags: importing JAX takes a moment)

    from pde.benchmark_run import run  # noqa: PLC0415

    device = jax.devices()[0]
    print(f"jax {jax.__version__} on {device.device_kind} ({jax.default_backend()} backend)", file=sys.stderr)
    return run(parser, args)


if __name__ == "__main__":
    main()
