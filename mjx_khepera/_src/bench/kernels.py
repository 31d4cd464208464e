"""How many kernels one control step launches: the instructions of the rollout's loop body in XLA's optimised
program, on whatever backend compiled it. On a GPU each fusion, copy, library call (dot, custom call) or nested loop
of the body is a launch every control step, and at the paper's batch those launches, not their arithmetic, set
the step's time (benchmarks/NOTES.md). The CPU's program fuses differently, so its count is a regression guard,
not the GPU's figure.
"""

from __future__ import annotations

import collections
import re

import jax
import numpy as np

from mjx_khepera._src.config import EnvConfig, static_part
from mjx_khepera._src.episode.model_params import model_params
from mjx_khepera._src.episode.rollout import _evaluator
from mjx_khepera._src.sim.arena import make_world, mjx_model
from mjx_khepera._src.tasks import task_of
from pde.genome import init_population

# Instructions that only name or rearrange values already in memory: no kernel of their own.
FREE = {"parameter", "get-tuple-element", "tuple", "constant", "bitcast", "after-all", "partition-id", "replica-id"}
_COMPUTATION = re.compile(r"^(?:ENTRY )?%?([\w.\-]+) .*\{$")
_OPCODE = re.compile(r"=\s+(?:\([^=]*?\)|\S+)\s+([a-z][a-z\-]*)\(")
_TRIP = re.compile(r'"known_trip_count":\{"n":"(\d+)"')
_BODY = re.compile(r"body=%?([\w.\-]+)")
_OP_NAME = re.compile(r'op_name="([^"]*)"')
# The control step's named scopes (episode.rollout.control_step, sim.env), innermost first where they nest:
# a kernel is counted under the innermost scope its root operation ran in; "score" is the rest of the step (its
# terms, the observation, the done flag), "unnamed" what XLA added without a name (copies of the loop's carry).
STAGES = ("noise", "collision", "keys", "network", "drive", "sense", "sums")


def computations(hlo: str) -> dict[str, list[str]]:
    """An optimised HLO module's computations: name -> its instruction lines."""
    found, current = {}, None
    for line in hlo.splitlines():
        match = _COMPUTATION.match(line)
        if match and not line.startswith(" "):
            current = found.setdefault(match.group(1), [])
        elif line.startswith("}"):
            current = None
        elif current is not None and line.strip():
            current.append(line.strip())
    return found


def stage(line: str) -> str:
    """The control-step stage (STAGES, else "score"; "unnamed") an instruction's operation was traced in."""
    found = _OP_NAME.search(line)
    if not found:
        return "unnamed"
    scopes = set(found.group(1).split("/"))
    return next((s for s in STAGES if s in scopes), "score")


def loop_body(hlo: str, trip_count: int) -> list[str]:
    """The kernel instructions (not FREE) of the body of the while loop that runs `trip_count` times (the
    rollout's scan over its control steps); [] where no loop has that count."""
    parts = computations(hlo)
    bodies = [
        _BODY.search(line).group(1)
        for lines in parts.values()
        for line in lines
        if " while(" in line and (trip := _TRIP.search(line)) and int(trip.group(1)) == trip_count
    ]
    if not bodies:
        return []
    return [line for line in parts[bodies[0]] if (op := _OPCODE.search(line)) and op.group(1) not in FREE]


def loop_body_kernels(hlo: str, trip_count: int) -> dict[str, int]:
    """Kernels of the rollout's loop body (`loop_body`) by opcode; {} where no loop has that count."""
    counts = collections.Counter(_OPCODE.search(line).group(1) for line in loop_body(hlo, trip_count))
    return dict(sorted(counts.items()))


def loop_body_stages(hlo: str, trip_count: int) -> dict[str, int]:
    """Kernels of the rollout's loop body by the control-step stage they belong to (`stage`)."""
    counts = collections.Counter(stage(line) for line in loop_body(hlo, trip_count))
    return {s: counts[s] for s in (*STAGES, "score", "unnamed") if counts[s]}


def control_step_kernels(cfg: EnvConfig, batch: int) -> dict:
    """The kernels one control step of `cfg`'s rollout launches at this batch on the default backend:
    {"backend", "batch", "kernels" (total), "by_opcode", "by_stage"}. Compiles the rollout once (not run)."""
    genomes = init_population(jax.random.key(0), batch, task_of(cfg).num_inputs, cfg.controller.num_hidden, 2)
    world = make_world(cfg)
    worlds = jax.tree.map(lambda x: np.broadcast_to(x, (batch,) + np.shape(x)), world)
    lowered = _evaluator(static_part(cfg), 0, None).lower(
        jax.random.key(0), mjx_model(cfg), genomes, worlds, model_params(cfg)
    )
    hlo, steps = lowered.compile().as_text(), cfg.sim.num_control_steps
    by_opcode = loop_body_kernels(hlo, steps)
    return {"backend": jax.default_backend(), "batch": batch, "kernels": sum(by_opcode.values()),
            "by_opcode": by_opcode, "by_stage": loop_body_stages(hlo, steps)}  # fmt: skip
