"""XLA:GPU autotunes: it compiles some operations several ways, times them on the machine at hand and keeps the
fastest, and the ways may round differently. A result then depends on what the process, or the machine, timed: the
paper command's RF results, compiled after phototaxis's in one process, differed from RF run alone on the same GPU
(benchmarks/NOTES.md). With autotuning off each kernel is chosen by rule, and the same config and seed gave the same
bits whatever ran before, on two GPUs, as fast (results/ablation/autotune.md decided it as a change of results).

`install()`, on `import mjx_khepera`, turns autotuning off for the process unless XLA_FLAGS already sets its level
(a user's choice stands). XLA reads its flags when a backend starts, so a process whose JAX computed on a GPU before
the import keeps autotuning, and is told so. The CPU ignores the flag. Standard library only: importing the package
stays fast."""

from __future__ import annotations

import os
import sys

LEVEL = "--xla_gpu_autotune_level"
BY_RULE = f"{LEVEL}=0"


def with_kernels_by_rule(flags: str) -> str:
    """XLA flags with autotuning off, unless they set its level themselves."""
    return flags if LEVEL in flags else f"{flags} {BY_RULE}".strip()


def _accelerator_started() -> bool:
    """Whether JAX has already started a backend other than the CPU's (whose kernels are not autotuned)."""
    bridge = sys.modules.get("jax._src.xla_bridge")
    return any(name != "cpu" for name in getattr(bridge, "_backends", None) or {})


def install() -> None:
    flags = os.environ.get("XLA_FLAGS", "")
    if LEVEL in flags:
        return
    if _accelerator_started():
        note = "note: JAX started before mjx_khepera was imported, so XLA:GPU keeps autotuning: a GPU's results may"
        print(f"{note} depend on what it timed (import mjx_khepera first, or set XLA_FLAGS={BY_RULE})", file=sys.stderr)
        return
    os.environ["XLA_FLAGS"] = with_kernels_by_rule(flags)
