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
from mjx_khepera._src.episode.rollout import _evaluator, noise_block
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


def _loops(lines: list[str]) -> list[tuple[int, str, str]]:
    """(trip count, body computation, the while instruction) of each loop of known trip count among `lines`."""
    found = []
    for line in lines:
        if " while(" in line and (trip := _TRIP.search(line)):
            found.append((int(trip.group(1)), _BODY.search(line).group(1), line))
    return found


def _kernels(lines: list[str]) -> list[str]:
    return [line for line in lines if (op := _OPCODE.search(line)) and op.group(1) not in FREE]


def step_loop(hlo: str, num_steps: int, block: int = 1) -> tuple[list[str], list[str]]:
    """The kernel instructions (not FREE) of the rollout's loop over its `num_steps` control steps: (those run every
    step, those run once a block of `block` steps). The loop runs num_steps // block blocks, each a loop of
    `block` steps (episode.rollout, its noise drawn a block ahead); with block 1, XLA may have folded the inner
    loop away. ([], []) where no such loop is found."""
    parts = computations(hlo)
    for trip, outer, _ in (loop for lines in parts.values() for loop in _loops(lines)):
        if trip != num_steps // block:
            continue
        inner = [(body, line) for t, body, line in _loops(parts[outer]) if t == block]
        if inner:
            body, loop = inner[0]
            return _kernels(parts[body]), [line for line in _kernels(parts[outer]) if line != loop]
        if block == 1:
            return _kernels(parts[outer]), []
    return [], []


def _per_step(every: list[str], once: list[str], block: int, key) -> dict[str, float]:
    """`step_loop`'s kernels counted by `key(line)`, each block's shared by its steps."""
    counts = collections.Counter(map(key, every))
    for line in once:
        counts[key(line)] += 1 / block
    return {k: round(v, 2) for k, v in counts.items()}


def _opcode(line: str) -> str:
    return _OPCODE.search(line).group(1)


def _by_opcode(every: list[str], once: list[str], block: int) -> dict[str, float]:
    return dict(sorted(_per_step(every, once, block, _opcode).items()))


def _by_stage(every: list[str], once: list[str], block: int) -> dict[str, float]:
    counts = _per_step(every, once, block, stage)
    return {s: counts[s] for s in (*STAGES, "score", "unnamed") if s in counts}


def named(lines: list[str]) -> list[str]:
    """Each kernel as "STAGE OPCODE OP_NAME" (its root operation's traced name, the jit's prefix cut), in program
    order: what a change must fuse away to cut the step's launches."""
    found = [(stage(line), _opcode(line), _OP_NAME.search(line)) for line in lines]
    return [f"{s} {op} {name.group(1).split('/', 1)[-1] if name else '-'}" for s, op, name in found]


def loop_body_kernels(hlo: str, num_steps: int, block: int = 1) -> dict[str, float]:
    """Kernels a control step launches (`step_loop`: those of each block shared by its steps) by opcode; {} where
    no loop runs the episode's steps."""
    return _by_opcode(*step_loop(hlo, num_steps, block), block)


def control_step_kernels(cfg: EnvConfig, batch: int) -> dict:
    """The kernels one control step of `cfg`'s rollout launches at this batch on the default backend, those its
    block of drawn-ahead noise launches shared by the block's steps: {"backend", "batch", "kernels" (total),
    "by_opcode", "by_stage", "block", "every_step", "per_block", "named" (`named`: those of every step)}. Compiles
    the rollout once (not run)."""
    genomes = init_population(jax.random.key(0), batch, task_of(cfg).num_inputs, cfg.controller.num_hidden, 2)
    world = make_world(cfg)
    worlds = jax.tree.map(lambda x: np.broadcast_to(x, (batch,) + np.shape(x)), world)
    lowered = _evaluator(static_part(cfg), 0, None).lower(
        jax.random.key(0), mjx_model(cfg), genomes, worlds, model_params(cfg)
    )
    block = noise_block(cfg.sim)
    every, once = step_loop(lowered.compile().as_text(), cfg.sim.num_control_steps, block)  # the HLO read once
    by_opcode = _by_opcode(every, once, block)
    return {"backend": jax.default_backend(), "batch": batch, "kernels": round(sum(by_opcode.values()), 1),
            "by_opcode": by_opcode, "by_stage": _by_stage(every, once, block), "block": block,
            "every_step": len(every), "per_block": len(once), "named": named(every)}  # fmt: skip
