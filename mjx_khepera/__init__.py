"""mjx_khepera: evolve Khepera robot controllers with the elitist Pareto Differential Evolution on MJX.

A reproduction, and extension, of Chin Kim On and Jason Teo, "Artificial Neural Controller Synthesis in
Autonomous Mobile Cognition" (2008). The public API is what this module exports (`__all__`), and `pde`'s:

- `make(task, **overrides)` -> `Environment`: a task's world to `reset` and `step` (a `State`: the network's
  inputs, the step's reward, done and metrics) and to `evaluate` (a batch of networks in one jitted call);
- `load_experiment(path, overrides)` / `run_experiment(cfg, out)`: the paper's whole experiment (evolve every
  repeat, test, write summary.json, report.md, plots), which returns its `Summary`;
- the results as typed values (`Summary`, `TestResults`, `Reading`, `Tests`, `Rate`, `RunRate`, `Average`,
  `Checks`, `Evolution`, `FrontMember`, `ControllerRow`) and their files (`read_summary`, `read_controllers`);
- the registries a new behaviour or optimiser is added to, one file and one registration each: `Task`,
  `register_task`, `TASKS`; `Algorithm` (`pde.algorithm`'s), `AlgorithmEntry`, `register_algorithm`, `ALGORITHMS`;
- `EnvConfig`, `ExperimentConfig`: the typed configs (`mjx_khepera._src.config`);
- `about()`: one line naming the version, the model code's fingerprint, JAX and its device.

Every other module is the toolkit's inside: importable, documented, and free to change between versions. The
layers, bottom up, each importing only its own and those below (README, Layout): config -> sim -> tasks ->
control -> episode -> evolution, cpu -> reporting -> experiment -> bench, campaign -> the commands
(`mjx_khepera._src.cli`). The configs are imported at once (no JAX); the rest loads on first use, so importing the
package (and every command's --help) stays fast.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from mjx_khepera._src import quiet
from mjx_khepera._src.config import ConfigError, EnvConfig, ExperimentConfig
from pde.lazy import attach

quiet.install()  # before MJX is imported: its notice that the optional Warp backend is absent stays off stdout

__version__ = "0.2.0"  # pyproject.toml reads it from here

if TYPE_CHECKING:
    from mjx_khepera._src.environment import Environment, make
    from mjx_khepera._src.episode.step import EpisodeStats, State
    from mjx_khepera._src.evolution.algorithms import ALGORITHMS, AlgorithmEntry
    from mjx_khepera._src.evolution.algorithms import register as register_algorithm
    from mjx_khepera._src.experiment.load import load_experiment
    from mjx_khepera._src.experiment.pipeline import run_experiment
    from mjx_khepera._src.provenance import about
    from mjx_khepera._src.reporting.result_files import read_controllers, read_summary
    from mjx_khepera._src.reporting.results import (
        Average,
        Checks,
        ControllerRow,
        Evolution,
        FrontMember,
        Rate,
        Reading,
        RunRate,
        Summary,
        TestResults,
        Tests,
    )
    from mjx_khepera._src.tasks import TASKS, Task
    from mjx_khepera._src.tasks import register as register_task
    from pde.algorithm import Algorithm

RESULT_TYPES = ("Summary", "TestResults", "Reading", "Tests", "Rate", "RunRate", "Average", "Checks", "Evolution",
                "FrontMember", "ControllerRow")  # fmt: skip
__getattr__, __dir__ = attach(
    __name__,
    {
        "make": "mjx_khepera._src.environment",
        "Environment": "mjx_khepera._src.environment",
        "load_experiment": "mjx_khepera._src.experiment.load",
        "run_experiment": "mjx_khepera._src.experiment.pipeline",
        "Task": "mjx_khepera._src.tasks",  # the package: the built-in tasks register themselves
        "TASKS": "mjx_khepera._src.tasks",
        "register_task": "mjx_khepera._src.tasks:register",
        "ALGORITHMS": "mjx_khepera._src.evolution.algorithms",
        "AlgorithmEntry": "mjx_khepera._src.evolution.algorithms",
        "register_algorithm": "mjx_khepera._src.evolution.algorithms:register",
        "about": "mjx_khepera._src.provenance",
        "Algorithm": "pde.algorithm",
        "State": "mjx_khepera._src.episode.step",
        "EpisodeStats": "mjx_khepera._src.episode.step",
        **dict.fromkeys(RESULT_TYPES, "mjx_khepera._src.reporting.results"),
        "read_summary": "mjx_khepera._src.reporting.result_files",
        "read_controllers": "mjx_khepera._src.reporting.result_files",
    },
)

__all__ = [
    "ALGORITHMS",
    "Algorithm",
    "AlgorithmEntry",
    "ConfigError",
    "EnvConfig",
    "Environment",
    "EpisodeStats",
    "ExperimentConfig",
    "State",
    "TASKS",
    "Task",
    "__version__",
    "about",
    "load_experiment",
    "make",
    "read_controllers",
    "read_summary",
    "register_algorithm",
    "register_task",
    "run_experiment",
    # the results (RESULT_TYPES)
    "Average",
    "Checks",
    "ControllerRow",
    "Evolution",
    "FrontMember",
    "Rate",
    "Reading",
    "RunRate",
    "Summary",
    "TestResults",
    "Tests",
]
