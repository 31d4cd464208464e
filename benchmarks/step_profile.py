"""Where a control step's time goes on the device: one rollout traced by JAX's profiler (CUPTI on a GPU), each
kernel of the rollout's loop body timed by the device itself and named by its stage (bench.kernels.STAGES).

For each paper experiment and batch: the wall time of a control step (the rollout's time over its steps), the
device's busy time a step (the sum of the loop-body kernels' mean durations), by stage and kernel, and the rest:
the time the device waits between kernels (launches and the loop's own bookkeeping). Where busy time is a small part
of the step, fewer or faster kernels cannot give much; where it is most, the named kernels are the work to cut.
Prints one line per experiment and batch, writes OUT.json.

    python benchmarks/step_profile.py OUT [--quick] [--batches 300,1500]

--quick: batch 16, 0.64 s episodes (a check of the script on a CPU, where kernels are the host's thunks).
"""

from __future__ import annotations

import collections
import glob
import json
import re
import statistics
import sys
import tempfile
import time

import jax
from step_program import rollout_inputs, timed_calls  # the sibling script's rollout, so both time the same program

from mjx_khepera._src.bench.kernels import stage, step_loop
from mjx_khepera._src.config import static_part
from mjx_khepera._src.episode.rollout import _evaluator, noise_block

_NAME = re.compile(r"^%?([\w.\-]+) = ")


def _device_events(path: str) -> list[tuple[str, float, float]]:
    """(HLO instruction, start ns, duration ns) of every kernel the device ran, from the profile's device planes
    (on a CPU, which has none, the host's XLA thunks)."""
    planes = list(jax.profiler.ProfileData.from_file(path).planes)
    devices = [p for p in planes if p.name.startswith("/device:")] or [p for p in planes if p.name == "/host:CPU"]
    found = []
    for plane in devices:
        for line in plane.lines:
            for event in line.events:
                # The annotation names the instruction that launched the kernel; inside a command buffer (a CUDA
                # graph, XLA:GPU's default for the loop's fusions) it names the buffer, and the kernel's own name
                # is its fusion's.
                op = str(dict(event.stats).get("hlo_op", event.name))
                if op.startswith("command_buffer"):
                    op = event.name
                if event.duration_ns > 0:
                    found.append((str(op), float(event.start_ns), float(event.duration_ns)))
    return found


def _profile(compiled, args) -> tuple[list[tuple[str, float, float]], float]:
    """The device's kernels during one run of `compiled`, and the run's wall time."""
    folder = tempfile.mkdtemp(prefix="step_profile_")
    options = jax.profiler.ProfileOptions()
    options.python_tracer_level = 0  # Python's calls are not what is timed, and tracing them slows the host
    with jax.profiler.trace(folder, profiler_options=options):
        begin = time.perf_counter()
        jax.block_until_ready(compiled(*args))
        wall = time.perf_counter() - begin
    return _device_events(glob.glob(f"{folder}/**/*.xplane.pb", recursive=True)[0]), wall


def _others(events: list[tuple[str, float, float]], body: dict, steps: int) -> list[list]:
    """[name, launches, us a control step] of the twelve kernels outside the loop's body (or unmatched to it) that
    took the most device time."""
    launches, total = collections.Counter(), collections.Counter()
    for op, _, duration in events:
        if op not in body:
            launches[op] += 1
            total[op] += duration
    return [[op, launches[op], round(ns / 1e3 / steps, 3)] for op, ns in total.most_common(12)]


def measure(name: str, batch: int, quick: bool) -> dict:
    cfg, args = rollout_inputs(name, batch, quick)
    steps = cfg.sim.num_control_steps
    compiled = _evaluator(static_part(cfg), 0, None).lower(*args).compile()
    every, _ = step_loop(compiled.as_text(), steps, noise_block(cfg.sim))
    body = {m.group(1): line for line in every if (m := _NAME.match(line))}
    wall_s, _ = timed_calls(compiled, args)
    events, traced_wall_s = _profile(compiled, args)
    # XLA names a fusion's kernel after its instruction, with "_" for "."; the annotation, where present, names it.
    by_kernel = {op.replace(".", "_"): op for op in body}
    events = [(op if op in body else by_kernel.get(op, op), start, duration) for op, start, duration in events]
    in_body = [(op, start, duration) for op, start, duration in events if op in body]
    durations = collections.defaultdict(list)
    for op, _, duration in in_body:
        durations[op].append(duration)
    mean_us = {op: statistics.fmean(d) / 1e3 for op, d in durations.items()}
    by_stage = collections.Counter()
    for op, us in mean_us.items():
        by_stage[stage(body[op])] += us
    span_us = (max(s + d for _, s, d in in_body) - min(s for _, s, _ in in_body)) / 1e3 if in_body else 0.0
    busy_us = sum(mean_us.values())
    kernels = sorted(mean_us.items(), key=lambda item: -item[1])
    return {
        "experiment": name,
        "batch": batch,
        "control_steps": steps,
        "loop_body_kernels": len(body),
        "kernels_seen": len(mean_us),
        "launches_per_kernel": statistics.median(len(d) for d in durations.values()) if durations else 0,
        "us_per_step_wall": wall_s / steps * 1e6,
        "us_per_step_profiled_wall": traced_wall_s / steps * 1e6,
        "us_per_step_device_span": span_us / steps,
        "us_per_step_busy": busy_us,
        "busy_share_of_span": busy_us / (span_us / steps) if span_us else 0.0,
        "busy_us_by_stage": {s: round(us, 3) for s, us in by_stage.most_common()},
        "us_per_step_all_kernels": sum(d for _, _, d in events) / 1e3 / steps,
        "other_kernels": _others(events, body, steps),
        "kernels_us": [[op, stage(body[op]), round(us, 3)] for op, us in kernels],
    }


def main() -> None:
    out, quick = sys.argv[1], "--quick" in sys.argv[2:]
    batches = [16] if quick else [300, 1500]
    if "--batches" in sys.argv:
        batches = [int(b) for b in sys.argv[sys.argv.index("--batches") + 1].split(",")]
    found = {"device": jax.devices()[0].device_kind, "jax": jax.__version__, "runs": []}
    for name in ("phototaxis", "rf_localization"):
        for batch in batches:
            row = measure(name, batch, quick)
            found["runs"].append(row)
            print(json.dumps({k: v for k, v in row.items() if k != "kernels_us"}), flush=True)
    with open(f"{out}.json", "w", encoding="utf-8") as f:
        json.dump(found, f, indent=1)


if __name__ == "__main__":
    main()
