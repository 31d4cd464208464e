"""How the CPU version may run, known without importing it: its modes and the cores this process may use."""

from __future__ import annotations

import os

MODES = ("processes", "threads", "pool")  # see cpu.sim.CpuSim


def available_cores() -> int:
    """The cores this process may run on (its affinity mask, which containers narrow), else os.cpu_count()."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1
