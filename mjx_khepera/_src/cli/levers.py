"""mjx-khepera levers (`mjx-khepera levers`): the evolution's steady-state generation under the
host-round-trip levers.

On a GPU, a generation at the paper's batch (10 repeats x 30 members x 5 episodes of 60 s) takes far longer than
its work: each iteration of a device loop can cost a host round trip (its predicate), and each device call one
more (launch, the log's fetch). The levers, each a compiled program of its own:

- `env.sim.scan_unroll` u: control steps per iteration of the episode's loop (1/u as many iterations);
- `optimiser.generations_per_call` k: generations per device call (evolution.generation.make_generations);
- `optimiser.refill_rounds_per_call` r: PDE's refill rounds (acceptance "dominates") bred and scored in one rollout
  (pde.breeding.refill), where one round a rollout runs up to `max_rounds` rollouts after the members' one;
- XLA's command buffers (CUDA graphs) with WHILE and CONDITIONAL commands, so a loop can run without the host:
  `--xla_gpu_enable_command_buffer=...`, read when jax starts, so those variants run in a child process.

For each variant: its first call (compile included) and the median per-generation time of steady calls, each
fetching the log's objectives as the run command does, and whether its objectives equal the baseline's (u 1,
k 1, r 1) bit for bit over the generations both ran. Writes FILE.json; prints one line per variant. Variants run
in this order: the baseline, each r, each k with each r, the command buffers (at u 1, r 1, each k), then each u
with each k; once --budget-s is spent the rest are recorded as skipped. --quick: a tiny dry run for the CPU.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from mjx_khepera._src.cli import hooks

# The command types XLA:GPU may put in a command buffer (xla.proto DebugOptions.CommandBufferCmdType): the
# default set plus the loops and conditionals.
COMMAND_BUFFERS = {
    "default": None,
    "cb_loops": "--xla_gpu_enable_command_buffer=FUSION,CUBLAS,CUBLASLT,CUSTOM_CALL,CONDITIONAL,WHILE",
    "cb_off": "--xla_gpu_enable_command_buffer=",
}


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="mjx-khepera levers", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument("--out", required=True, type=Path, help="the JSON file to write")
    p.add_argument("--overwrite", action="store_true", help="replace --out if it exists")
    p.add_argument(
        "--config", default="configs/phototaxis.yaml", help="the experiment (default: the paper's phototaxis)"
    )
    p.add_argument("--unrolls", default="1,2,4,8", help="scan_unroll values, comma separated")
    p.add_argument("--ks", default="1,10", help="generations_per_call values, comma separated")
    p.add_argument("--rounds", default="1,4", help="refill_rounds_per_call values, comma separated")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a config override, every variant")
    sets = ", ".join(list(COMMAND_BUFFERS)[1:])
    p.add_argument("--command-buffers", default="cb_loops",
                   help=f"XLA flag sets ({sets}), each in a child process at u 1 and each k; '': none")  # fmt: skip
    p.add_argument("--generations", type=int, default=10, help="timed generations per variant (at least 2 calls)")
    p.add_argument("--budget-s", type=float, default=190.0, help="no variant starts after this many seconds")
    p.add_argument("--quick", action="store_true", help="tiny: configs/smoke.yaml, u 1,2, k 1,3, 3 generations")
    p.add_argument("--flags", default="default", help=argparse.SUPPRESS)  # the child's flag set's name
    return p


def variants(unrolls: list[int], ks: list[int], rounds: list[int] = (1,)) -> list[tuple[int, int, int]]:
    """(u, k, r) in the order that matters most if the budget runs out: the baseline, r alone, k with each r, u
    alone, u with k."""
    order = (
        [(1, 1, 1)] + [(1, 1, r) for r in rounds if r != 1] + [(1, k, r) for k in ks for r in (1, *rounds) if k != 1]
    )
    order = list(dict.fromkeys(order))  # r 1 may be named twice
    return order + [(u, k, 1) for u in unrolls for k in ks if u != 1]


def measure(
    config: str, overrides: list[str], variant: tuple[int, int, int], generations: int
) -> tuple[dict, np.ndarray]:
    """One variant (u, k, r): (its timings, the (generations, R, pop, 2) objectives it logged)."""
    import jax

    from mjx_khepera._src.evolution.generation import init_evolution, make_generations
    from mjx_khepera._src.evolution.settings import run_plan, run_settings
    from mjx_khepera._src.experiment import load_experiment

    unroll, k, rounds = variant
    levers = [f"env.sim.scan_unroll={unroll}", f"optimiser.generations_per_call={k}"]
    cfg = load_experiment(config, [*overrides, *levers, f"optimiser.refill_rounds_per_call={rounds}"])
    plan = run_plan(cfg)
    step, settings, evolution = make_generations(cfg), run_settings(plan), init_evolution(plan)
    jax.block_until_ready((evolution, settings))
    logged, calls = [], []
    for _ in range(1 + max(2, -(-generations // k))):  # the first call compiles
        tick = time.perf_counter()
        evolution, objectives, _ = step(evolution, settings, k)
        logged.append(np.asarray(objectives))  # the fetch the run command makes each call
        calls.append(time.perf_counter() - tick)
    per = [s / k for s in calls[1:]]
    o = cfg.optimiser
    result = {
        **named(variant), "first_call_s": calls[0],
        "compile_s": max(0.0, calls[0] - k * float(np.median(per))),
        "generation_s": float(np.median(per)), "generation_s_min": float(np.min(per)),
        "timed_generations": k * (len(calls) - 1), "evolution_100_s": 100 * float(np.median(per)),
        "batch": f"{o.repeats} repeats x {o.population} members x {o.episodes_per_evaluation} episodes x "
        f"{cfg.env.sim.episode_s:g} s ({cfg.env.sim.num_control_steps} control steps)",
    }  # fmt: skip
    return result, np.concatenate(logged)


def named(variant: tuple[int, int, int]) -> dict:
    return dict(zip(("unroll", "generations_per_call", "refill_rounds_per_call"), variant))


def compare(objectives: np.ndarray, baseline: np.ndarray) -> dict:
    n = min(len(objectives), len(baseline))
    a, b = objectives[:n], baseline[:n]
    diff = np.abs(a - b)
    return {
        "compared_generations": n,
        "bitwise_equal_to_baseline": bool(np.array_equal(a, b, equal_nan=True)),
        "max_abs_diff": float(np.nanmax(diff)) if np.isfinite(diff).any() else 0.0,
    }


def run_variants(args, pairs, baseline: np.ndarray | None, start: float) -> tuple[list[dict], np.ndarray | None]:
    rows = []
    for variant in pairs:
        name = "{} u{} k{} r{}".format(args.flags, *variant)
        if time.perf_counter() - start > args.budget_s:
            rows.append({"flags": args.flags, **named(variant), "skipped": "budget spent"})
            print(f"{name}: skipped (budget of {args.budget_s:g} s spent)", flush=True)
            continue
        print(f"{name}: compiling and timing ...", flush=True)
        try:
            row, objectives = measure(args.config, args.overrides, variant, args.generations)
        except Exception as error:  # noqa: BLE001  (one failing variant must not lose the others)
            rows.append({"flags": args.flags, **named(variant), "error": repr(error)[:500]})
            print(f"{name}: failed: {error!r}"[:300], flush=True)
            continue
        if baseline is None:
            baseline = objectives
        row = {"flags": args.flags, **row, **compare(objectives, baseline)}
        rows.append(row)
        print(f"{name}: {1000 * row['generation_s']:.1f} ms a generation (100: {row['evolution_100_s']:.2f} s), "
              f"first call {row['first_call_s']:.1f} s, compile {row['compile_s']:.1f} s, bitwise equal to the "
              f"baseline: {row['bitwise_equal_to_baseline']} ({row['compared_generations']} generations)",
              flush=True)  # fmt: skip
    return rows, baseline


def child(args, flags: str, ks: list[int], baseline: np.ndarray, left_s: float) -> list[dict]:
    """The variants at u 1 under one XLA flag set, in a fresh process (XLA reads its flags once, at start)."""
    env = {**os.environ, "XLA_FLAGS": f"{os.environ.get('XLA_FLAGS', '')} {COMMAND_BUFFERS[flags]}".strip()}
    out = args.out.with_name(f"{args.out.stem}.{flags}.json")
    np.save(out.with_suffix(".baseline.npy"), baseline)
    command = [
        sys.executable,
        "-m",
        "mjx_khepera",
        "levers",
        "--out",
        str(out),
        "--config",
        args.config,
        "--unrolls",
        "1",
        "--ks",
        ",".join(map(str, ks)),
        "--rounds",
        "1",
        "--command-buffers",
        "",
        "--generations",
        str(args.generations),
        "--budget-s",
        str(max(0.0, left_s - 30)),
        "--flags",
        flags,
    ]
    command += ["--quick"] if args.quick else []  # fmt: skip
    command += [item for pair in (("--set", s) for s in args.set) for item in pair]
    print(f"{flags}: child process with XLA_FLAGS={env['XLA_FLAGS']!r}", flush=True)
    try:
        done = subprocess.run(command, env=env, timeout=max(30.0, left_s), text=True, capture_output=True)
    except subprocess.TimeoutExpired:
        return [{"flags": flags, "error": f"timed out after {left_s:.0f} s"}]
    print(done.stdout, end="", flush=True)
    out.with_suffix(".baseline.npy").unlink(missing_ok=True)
    if done.returncode != 0 or not out.is_file():
        return [{"flags": flags, "xla_flags": env["XLA_FLAGS"], "error": done.stderr[-1500:]}]
    return [{**r, "xla_flags": env["XLA_FLAGS"]} for r in json.loads(out.read_text(encoding="utf-8"))["variants"]]


def step_kernels(args) -> dict:
    """The kernels of one control step of the config's rollout, at a batch of the paper's 300 (tiny with --quick)."""
    from mjx_khepera._src.bench.kernels import control_step_kernels  # noqa: PLC0415
    from mjx_khepera._src.experiment import load_experiment  # noqa: PLC0415

    cfg = load_experiment(args.config, args.overrides)
    return control_step_kernels(cfg.env, 8 if args.quick else 300)


@hooks.command
def main(argv: list[str] | None = None) -> int:
    start, parser = time.perf_counter(), build_parser()
    args = parser.parse_args(argv)
    if args.out.exists() and not args.overwrite and args.flags == "default":
        parser.error(f"{args.out} exists; give --overwrite to replace it, or another --out")
    hooks.install()
    args.overrides = ["devices=1", *args.set]
    if args.quick:  # new defaults; what the command line names still wins
        parser.set_defaults(config="configs/smoke.yaml", unrolls="1,2", ks="1,3", generations=3)
        args = parser.parse_args(argv)
        args.overrides = ["devices=1", "env.sim.episode_s=1.28", "optimiser.repeats=1", "optimiser.population=6",
                          "optimiser.params.acceptance=dominates", *args.set]  # fmt: skip
    import jax

    unrolls, ks, rounds = ([int(x) for x in values.split(",")] for values in (args.unrolls, args.ks, args.rounds))
    device = f"{jax.devices()[0].platform}: {jax.devices()[0].device_kind} x{jax.device_count()}"
    print(f"levers on {device}, jax {jax.__version__}, {args.config} {' '.join(args.overrides)}, flags {args.flags}, "
          f"XLA_FLAGS={os.environ.get('XLA_FLAGS', '')!r}", flush=True)  # fmt: skip
    kernels = step_kernels(args) if args.flags == "default" else None
    if kernels is not None:
        print(f"control step: {kernels['kernels']} kernels {kernels['by_opcode']} at batch {kernels['batch']} on "
              f"{kernels['backend']} (the rollout's loop body in XLA's optimised program); by stage "
              f"{kernels['by_stage']}", flush=True)  # fmt: skip
    baseline_file = args.out.with_suffix(".baseline.npy")
    baseline = np.load(baseline_file) if args.flags != "default" and baseline_file.is_file() else None
    pairs = variants(unrolls, ks, rounds)
    first = [p for p in pairs if p[0] == 1]  # the baseline, r and k first, then command buffers, then unroll
    rows, baseline = run_variants(args, first, baseline, start)
    for flags in [f for f in args.command_buffers.split(",") if f]:
        if baseline is not None:
            rows += child(args, flags, ks, baseline, args.budget_s + 20 - (time.perf_counter() - start))
    more, _ = run_variants(args, [p for p in pairs if p[0] != 1], baseline, start)
    rows += more
    result = {
        "device": device, "jax": jax.__version__, "config": args.config, "overrides": args.overrides,
        "flags": args.flags, "xla_flags": os.environ.get("XLA_FLAGS", ""),
        "baseline": "unroll 1, generations_per_call 1, refill_rounds_per_call 1, default XLA flags",
        "wall_s": time.perf_counter() - start,
        "control_step_kernels": kernels, "variants": rows,
    }  # fmt: skip
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {args.out} ({result['wall_s']:.0f} s)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
