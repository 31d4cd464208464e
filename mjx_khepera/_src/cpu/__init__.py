"""The CPU version: the arena's MuJoCo model stepped by MuJoCo C on every core, sensors, controller and fitness
in numpy through the functions the JAX path uses, so the two cannot drift.

`make_sim(cfg)` builds the model and the workers; `evaluate(seed, sim, genomes, worlds, cfg)` is
`rollout.evaluate`'s twin; `agreement` compares the two backends' trajectories and episode statistics.
"""

from typing import TYPE_CHECKING

from mjx_khepera._src.cpu.cores import MODES, available_cores
from pde.lazy import attach

if TYPE_CHECKING:
    from mjx_khepera._src.cpu.c_rollout import evaluate, num_chunks
    from mjx_khepera._src.cpu.c_sim import (
        MIN_C_LS_ITERATIONS,
        CpuSim,
        Stepper,
        c_model,
        close_sim,
        make_sim,
        physics_step,
    )

# The rest imports MuJoCo and JAX: it loads on first use, so `cpu.cores` (the benchmark's --help) stays fast.
__getattr__, __dir__ = attach(
    __name__,
    {
        "evaluate": "mjx_khepera._src.cpu.c_rollout",
        "num_chunks": "mjx_khepera._src.cpu.c_rollout",
        **dict.fromkeys(
            ("MIN_C_LS_ITERATIONS", "CpuSim", "Stepper", "c_model", "close_sim", "make_sim", "physics_step"),
            "mjx_khepera._src.cpu.c_sim",
        ),
    },
)

__all__ = [
    "MIN_C_LS_ITERATIONS",
    "MODES",
    "CpuSim",
    "Stepper",
    "available_cores",
    "c_model",
    "close_sim",
    "evaluate",
    "make_sim",
    "num_chunks",
    "physics_step",
]
