"""The work of `python -m pde.benchmarks` (pde/benchmarks.py): run PDE, our NSGA-II or pymoo's NSGA2 on a ZDT
problem, write the front and its hypervolume as JSON.

Equal evaluations: every algorithm evaluates its initial population and then P members a generation, so
`--generations G` costs P (G + 1) evaluations for each (pymoo runs G + 1 of its generations, the first being
its initial population's).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from collections.abc import Sequence
from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from pde.baselines import nsga2
from pde.genome import init_real_population
from pde.params import PARENT_SELECTIONS, PDEParams
from pde.pareto import first_occurrence_mask, global_front_mask, hypervolume, nondominated_mask
from pde.problems import Problem, get_problem, true_front_hypervolume
from pde.runner import RunHistory, RunState, advance, init_state
from pde.variation import real_vector_variation

# Integer codes that --set also takes by name, e.g. parent_selection=extremes, tournament=rank.
NAMED_CODES = {"parent_selection": PARENT_SELECTIONS, "tournament": nsga2.TOURNAMENTS}


def parse_overrides(pairs: Sequence[str], params_type: type = PDEParams, defaults: dict | None = None):
    """`name=value` pairs -> a params NamedTuple (PDEParams or nsga2.NSGA2Params) over `defaults`; a ValueError
    naming an unknown or malformed key."""
    values: dict[str, float | int | bool] = dict(defaults or {})
    for pair in pairs:
        name, sep, text = pair.partition("=")
        if not sep or name not in params_type._fields:
            raise ValueError(f"--set {pair!r}: expected NAME=VALUE, NAME one of {params_type._fields}")
        kind = type(params_type._field_defaults[name])
        if text in NAMED_CODES.get(name, ()):
            values[name] = NAMED_CODES[name].index(text)
            continue
        try:
            values[name] = _boolean(text) if kind is bool else kind(text)
        except ValueError:
            raise ValueError(f"--set {name}: {text!r} is not a valid {kind.__name__}") from None
    return params_type(**values)


def _boolean(text: str) -> bool:
    if text.lower() not in ("0", "1", "true", "false"):
        raise ValueError(text)
    return text.lower() in ("1", "true")


def _plain(value):
    """A params leaf as JSON data (bools stay bools)."""
    return value if isinstance(value, (bool, int, float)) else float(value)


def pymoo_params() -> dict:
    """What pymoo_nsga2 runs: pymoo's NSGA2 with every default (its own words for them)."""
    return {
        "library": "pymoo NSGA2, defaults",
        "sampling": "FloatRandomSampling",
        "selection": "TournamentSelection(binary_tournament, comp_by_dom_and_crowding)",
        "crossover": "SBX(eta=15, prob=0.9, prob_var=0.5)",
        "mutation": "PM(eta=20, prob=0.9, prob_var=1/n_var)",
        "survival": "RankAndCrowding(cd)",
        "eliminate_duplicates": True,
    }


def _finite(value):
    """JSON data with NaN and inf as null (JSON has no NaN)."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def start_runs(key: jax.Array, problem: Problem, num_runs: int, num_members: int, dim: int) -> RunState:
    """`num_runs` initial states stacked on a leading axis."""

    def start(run_key: jax.Array) -> RunState:
        k_init, k_run = jax.random.split(run_key)
        population = init_real_population(k_init, num_members, dim, problem.low, problem.high)
        return init_state(k_run, population, problem.evaluate)

    return jax.jit(jax.vmap(start))(jax.random.split(key, num_runs))


def write_json_atomically(path: str, payload: dict) -> None:
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix=".json")
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as file:
            json.dump(_finite(payload), file, indent=1, allow_nan=False)
        os.replace(temporary, path)
    except BaseException:
        os.unlink(temporary)
        raise


@jax.jit
def _global_front(objectives: jax.Array, reference: jax.Array) -> tuple[jax.Array, jax.Array]:
    """(runs, pop, m) -> (runs * pop,) mask of the distinct global front, and its hypervolume."""
    flat = objectives.reshape(-1, objectives.shape[-1])
    mask = global_front_mask(flat) & first_occurrence_mask(flat)
    return mask, hypervolume(flat, reference, mask)


def summarise(objectives: jax.Array, reference: jax.Array) -> tuple[list, float]:
    """(runs, pop, 2) final objectives -> (distinct global front sorted by f1, its hypervolume)."""
    mask, volume = _global_front(objectives, reference)
    points = np.asarray(objectives).reshape(-1, objectives.shape[-1])[np.asarray(mask)]
    return points[np.argsort(points[:, 0])].tolist(), float(volume)


def evolve(args: argparse.Namespace, problem: Problem, params: PDEParams, reference: jax.Array, true_volume: float):
    """All generations in jitted chunks of `--progress-every`, a progress line after each.
    Returns the final (vmapped) RunState and the per-run (runs, generations) RunHistory as numpy."""
    dim = problem.num_variables if args.num_variables is None else args.num_variables
    variation_fn = real_vector_variation(low=problem.low, high=problem.high)
    state = start_runs(jax.random.key(args.seed), problem, args.runs, args.population, dim)
    compiled, histories, done, started = {}, [], 0, time.perf_counter()
    while done < args.generations:
        length = min(args.progress_every, args.generations - done)
        if length not in compiled:
            chunk = partial(
                advance,
                evaluate_fn=problem.evaluate,
                params=params,
                num_generations=length,
                variation_fn=variation_fn,
                reference=reference,
            )
            compiled[length] = jax.jit(jax.vmap(chunk))
        state, history = compiled[length](state)
        histories.append(jax.device_get(history))
        done += length
        progress(args, done, history, true_volume, started)
    return state, jax.tree.map(lambda *parts: np.concatenate(parts, axis=1), *histories)


class NSGA2Run(NamedTuple):
    """One NSGA-II run of the benchmark: the algorithm's state, the offspring handed out last and their
    objectives (evaluated), the next generation's key."""

    state: nsga2.NSGA2State
    population: jax.Array
    objectives: jax.Array
    key: jax.Array


def start_nsga2(key: jax.Array, problem: Problem, num_runs: int, num_members: int, dim: int, params) -> NSGA2Run:
    """`num_runs` NSGA-II runs, their initial populations evaluated (uniform in the box, as pymoo samples)."""

    def start(run_key: jax.Array) -> NSGA2Run:
        k_init, k_alg, k_run = jax.random.split(run_key, 3)
        initial = init_real_population(k_init, num_members, dim, problem.low, problem.high)
        state, population = nsga2.init(k_alg, initial, params)
        return NSGA2Run(state, population, problem.evaluate(None, population), k_run)

    return jax.jit(jax.vmap(start))(jax.random.split(key, num_runs))


def nsga2_front(run: NSGA2Run) -> jax.Array:
    """(P, m) objectives of the population after the last evaluated offspring met the survival (pymoo's result)."""
    return nsga2.final_survivors(run.state, run.population, run.objectives)[1]


def advance_nsga2(run: NSGA2Run, problem: Problem, params, num_generations: int, reference: jax.Array):
    """`num_generations` steps, each followed by the evaluation of its offspring; the history records the
    population after their survival (as `nsga2_front`)."""

    def generation(carry: NSGA2Run, _) -> tuple[NSGA2Run, RunHistory]:
        key, k_step = jax.random.split(carry.key)
        state, population, info = nsga2.step(k_step, carry.state, carry.population, carry.objectives, params)
        carry = NSGA2Run(state, population, problem.evaluate(None, population), key)
        objectives = nsga2_front(carry)
        front = nondominated_mask(objectives)
        volume = hypervolume(objectives, reference, front)
        record = RunHistory(volume, jnp.sum(front).astype(jnp.int32), info.num_parents)
        return carry, record

    return jax.lax.scan(generation, run, None, length=num_generations)


def evolve_nsga2(args: argparse.Namespace, problem: Problem, params, reference: jax.Array, true_volume: float):
    """As `evolve`, for our NSGA-II: the final (P, m) objectives per run and the (runs, generations) history."""
    dim = problem.num_variables if args.num_variables is None else args.num_variables
    run = start_nsga2(jax.random.key(args.seed), problem, args.runs, args.population, dim, params)
    compiled, histories, done, started = {}, [], 0, time.perf_counter()
    while done < args.generations:
        length = min(args.progress_every, args.generations - done)
        if length not in compiled:
            chunk = partial(advance_nsga2, problem=problem, params=params, num_generations=length, reference=reference)
            compiled[length] = jax.jit(jax.vmap(chunk))
        run, history = compiled[length](run)
        histories.append(jax.device_get(history))
        done += length
        progress(args, done, history, true_volume, started)
    final = jax.jit(jax.vmap(nsga2_front))(run)
    return final, jax.tree.map(lambda *parts: np.concatenate(parts, axis=1), *histories)


def progress(args: argparse.Namespace, done: int, history: RunHistory, true_volume: float, started: float) -> None:
    volume = float(np.mean(history.hypervolume[:, -1]))
    print(
        f"[{args.algorithm} {args.problem}] gen {done}/{args.generations} hv {volume:.4f} ({volume / true_volume:.1%} "
        f"of true) front {np.mean(history.front_size[:, -1]):.0f} {time.perf_counter() - started:.1f}s",
        file=sys.stderr,
        flush=True,
    )


def algorithm_params(parser: argparse.ArgumentParser, args: argparse.Namespace, problem: Problem):
    """The chosen algorithm's params (--set over its defaults; NSGA-II's bounds are the problem's), checked."""
    if args.algorithm == "pymoo_nsga2":
        if args.overrides:
            parser.error("--set: pymoo_nsga2 runs pymoo's NSGA2 with its defaults; --set is for pde and nsga2")
        return None
    try:
        if args.algorithm == "nsga2":
            bounds = {"low": problem.low, "high": problem.high, "min_hidden": 0}
            params = parse_overrides(args.overrides, nsga2.NSGA2Params, bounds)
            unit = ("crossover_prob", "crossover_var_prob", "mutation_prob")
        else:
            params = parse_overrides(args.overrides)
            unit = ("crossover_rate", "mutation_rate", "max_parent_fraction")
    except ValueError as error:
        parser.error(str(error))
    for name in unit:
        if not 0.0 <= getattr(params, name) <= 1.0:
            parser.error(f"--set {name}: must be in [0, 1], got {getattr(params, name)}")
    for name, names in NAMED_CODES.items():
        if name in params._fields and not 0 <= getattr(params, name) < len(names):
            parser.error(f"--set {name}: one of {list(names)} (or 0-{len(names) - 1}), got {getattr(params, name)}")
    return params


def run(parser: argparse.ArgumentParser, args: argparse.Namespace) -> dict:
    """Run, write the JSON and return what was written."""
    problem = get_problem(args.problem)
    params = algorithm_params(parser, args, problem)
    reference = jnp.asarray(args.reference, jnp.float32)
    true_volume = true_front_hypervolume(problem, tuple(args.reference))
    started = time.perf_counter()
    if args.algorithm == "pde":
        state, history = evolve(args, problem, params, reference, true_volume)
        final = state.objectives
    elif args.algorithm == "nsga2":
        final, history = evolve_nsga2(args, problem, params, reference, true_volume)
    else:
        from pde.benchmark_pymoo import evolve_pymoo  # noqa: PLC0415 (pymoo is an optional extra)

        final, history = evolve_pymoo(args, problem, reference, true_volume)
    front, volume = summarise(jnp.asarray(final), reference)
    per_run = [
        {
            "hypervolume": float(history.hypervolume[r, -1]),
            "ratio": float(history.hypervolume[r, -1] / true_volume),
            "front_size": int(history.front_size[r, -1]),
            "hypervolume_history": history.hypervolume[r].tolist(),
        }
        for r in range(args.runs)
    ]
    run_volumes = np.array([r["hypervolume"] for r in per_run])
    payload = {
        "problem": args.problem,
        "algorithm": args.algorithm,
        "num_variables": problem.num_variables if args.num_variables is None else args.num_variables,
        "population": args.population,
        "generations": args.generations,
        "evaluations": args.population * (args.generations + 1),
        "runs": args.runs,
        "seed": args.seed,
        "params": pymoo_params() if params is None else {k: _plain(v) for k, v in params._asdict().items()},
        "bound_repair": "clip",
        "reference": list(args.reference),
        "front": front,
        "hypervolume": volume,
        "true_front_hypervolume": true_volume,
        "ratio": volume / true_volume,
        "per_run_hypervolume": {
            "mean": float(run_volumes.mean()),
            "std": float(run_volumes.std(ddof=1)) if args.runs > 1 else 0.0,
            "min": float(run_volumes.min()),
            "max": float(run_volumes.max()),
        },
        "per_run": per_run,
        "wall_s": time.perf_counter() - started,
    }
    write_json_atomically(args.json, payload)
    return payload
