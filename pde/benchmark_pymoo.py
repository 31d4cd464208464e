"""pymoo's NSGA2 (Blank & Deb, IEEE Access 2020; pymoo 0.6) on a ZDT problem, for `python -m pde.benchmarks
--algorithm pymoo_nsga2`: the reference our JAX NSGA-II (pde.baselines.nsga2) and our PDE are checked against.

pymoo is an optional extra (`pip install -e ".[pymoo]"`), imported only here. Every default of pymoo's NSGA2
is kept; pymoo's own ZDT problems are solved (the same functions as pde.problems'), one run per seed
(--seed, --seed + 1, ...), each for G + 1 of pymoo's generations (its first evaluates the initial population),
so P (G + 1) evaluations as our algorithms'. The hypervolume is ours (pde.pareto), after each generation, of
the first front of pymoo's population.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

from pde.pareto import hypervolume, nondominated_mask
from pde.problems import Problem
from pde.runner import RunHistory


def pymoo_modules():
    """pymoo's NSGA2, get_problem, minimize and Callback, or an ImportError that says how to install pymoo."""
    try:
        nsga2 = importlib.import_module("pymoo.algorithms.moo.nsga2")
        problems = importlib.import_module("pymoo.problems")
        optimize = importlib.import_module("pymoo.optimize")
        callback = importlib.import_module("pymoo.core.callback")
    except ImportError as error:
        raise ImportError("--algorithm pymoo_nsga2 needs pymoo: pip install -e '.[pymoo]'") from error
    return nsga2.NSGA2, problems.get_problem, optimize.minimize, callback.Callback


@jax.jit
def _front_record(objectives: jax.Array, reference: jax.Array) -> tuple[jax.Array, jax.Array]:
    front = nondominated_mask(objectives)
    return hypervolume(objectives, reference, front), jnp.sum(front)


def evolve_pymoo(args: argparse.Namespace, problem: Problem, reference: jax.Array, true_volume: float):
    """`args.runs` pymoo runs: their final (runs, P, m) objectives and the per-generation (runs, G) history
    (after each of pymoo's generations past its first)."""
    nsga2, get_problem, minimize, callback_type = pymoo_modules()
    dim = problem.num_variables if args.num_variables is None else args.num_variables

    class Record(callback_type):
        def __init__(self) -> None:
            super().__init__()
            self.volumes, self.front_sizes = [], []

        def notify(self, algorithm) -> None:
            objectives = jnp.asarray(algorithm.pop.get("F"), jnp.float32)
            volume, size = _front_record(objectives, reference)
            self.volumes.append(float(volume))
            self.front_sizes.append(int(size))

    finals, volumes, sizes, started = [], [], [], time.perf_counter()
    for r in range(args.runs):
        record = Record()
        result = minimize(
            get_problem(args.problem, n_var=dim),
            nsga2(pop_size=args.population),
            ("n_gen", args.generations + 1),
            seed=args.seed + r,
            callback=record,
            verbose=False,
        )
        final = np.asarray(result.pop.get("F"), np.float32)
        # pymoo may return fewer members when it cannot make enough new ones: NaN rows (ignored) fill the shape.
        finals.append(np.pad(final, ((0, args.population - len(final)), (0, 0)), constant_values=np.nan))
        volumes.append(record.volumes[1:])  # the first is the initial population's
        sizes.append(record.front_sizes[1:])
        print(
            f"[pymoo_nsga2 {args.problem}] run {r + 1}/{args.runs} (seed {args.seed + r}) hv {volumes[-1][-1]:.4f} "
            f"({volumes[-1][-1] / true_volume:.1%} of true) {time.perf_counter() - started:.1f}s",
            file=sys.stderr,
            flush=True,
        )
    history = RunHistory(
        np.asarray(volumes), np.asarray(sizes), np.full((args.runs, args.generations), args.population)
    )
    return np.stack(finals), history
