"""mjx_khepera: evolve Khepera robot controllers with the elitist Pareto Differential Evolution on MJX.

A reproduction, and extension, of Chin Kim On and Jason Teo, "Artificial Neural Controller Synthesis in
Autonomous Mobile Cognition" (2008). The public API is what this module exports (`__all__`), and `pde`'s:

- `make(task, **overrides)` -> `Environment`: a task's world to `reset` and `step` (a `State`: the network's
  inputs, the step's reward, done and metrics) and to `evaluate` (a batch of networks in one jitted call);
- `load_experiment(path, overrides)` / `run_experiment(cfg, out)`: the paper's whole experiment (evolve every
  repeat, test, write summary.json, report.md, plots), which returns its `Summary`;
- the results as typed values (`Summary`, `TestResults`, `Reading`, `Tests`, `Rate`, `RunRate`, `Average`,
  `Checks`, `EvolutionSummary`, `FrontMember`, `ControllerRow`) and their files (`read_summary`, `read_controllers`);
- the registries a new behaviour or optimiser is added to, one file and one registration each: `Task`,
  `register_task`, `TASKS`; `Algorithm` (`pde.algorithm`'s), `AlgorithmEntry`, `register_algorithm`, `ALGORITHMS`;
- `EnvConfig`, `ExperimentConfig`: the typed configs; `config`, every config section and its defaults (`DEFAULT`,
  `to_dict`, `moving_source_config`, ...); `check(cfg)`: a config validated as `load_experiment` does;
- worlds: `make_world`, `stack_worlds`, `mjx_model`, `compile_model` (the MuJoCo C model), `arena_boxes`;
  `sensors` (Webots' IR and light readings), `WorldParams`, `WORLD_SECTIONS` and `traced_names` (what a world
  takes as traced numbers), `model_params` and `param_ranks`;
- episodes: `make_evaluator` and `broadcast_batch` (the batched rollout), `make_tracer` (a traced episode),
  `task_of`, `NUM_OUTPUTS`; `braitenberg`, the hand-wired vehicles;
- results as a reader meets them: `plots`, `report` (report.md's sections), `published` (the paper's own tables),
  `retest` (a finished run's controllers tested again, animated); `benchmark(argv)` (`mjx-khepera bench`) with
  `read_benchmark` (its FILE.json, typed: `BenchResult`, whose rows, ratios and crossover read alike from every
  version's files) and `benchmark_markdown`;
- `about()`: one line naming the version, the model code's fingerprint, JAX and its device;
  `enable_compilation_cache()`: the compilation cache of the commands and `run_experiment` for the whole process
  (`make`'s `Environment.evaluate` included).

Everything under `mjx_khepera._src` is the toolkit's inside: importable, documented, and free to change between
versions. The configs are imported at once (no JAX); the rest loads on first use, so importing the package (and
every command's --help) stays fast.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from mjx_khepera._src import kernel_choice, quiet
from mjx_khepera._src.config import ConfigError, EnvConfig, ExperimentConfig
from pde.lazy import attach

quiet.install()  # before MJX is imported: its notice that the optional Warp backend is absent stays off stdout
kernel_choice.install()  # before JAX starts a GPU: XLA:GPU's kernels chosen by rule, not by timing them

__version__ = "0.2.0"  # pyproject.toml reads it from here

if TYPE_CHECKING:
    from mjx_khepera._src import config
    from mjx_khepera._src.bench.outputs import markdown as benchmark_markdown
    from mjx_khepera._src.bench.result import BenchResult
    from mjx_khepera._src.bench.result import read_bench as read_benchmark
    from mjx_khepera._src.cli.benchmark import main as benchmark
    from mjx_khepera._src.compile_cache import enable_compilation_cache
    from mjx_khepera._src.config.traced import traced_names
    from mjx_khepera._src.control import braitenberg
    from mjx_khepera._src.control.network import NUM_OUTPUTS
    from mjx_khepera._src.environment import Environment, make
    from mjx_khepera._src.episode.model_params import model_params, param_ranks
    from mjx_khepera._src.episode.rollout import broadcast_batch, make_evaluator
    from mjx_khepera._src.episode.step import EpisodeStats, State
    from mjx_khepera._src.episode.trace import make_tracer
    from mjx_khepera._src.evolution.algorithms import ALGORITHMS, AlgorithmEntry
    from mjx_khepera._src.evolution.algorithms import register as register_algorithm
    from mjx_khepera._src.experiment import retest
    from mjx_khepera._src.experiment.load import check, load_experiment
    from mjx_khepera._src.experiment.pipeline import run_experiment
    from mjx_khepera._src.provenance import about
    from mjx_khepera._src.reporting import plots, published, report
    from mjx_khepera._src.reporting.csv_files import read_controllers
    from mjx_khepera._src.reporting.result_files import read_summary
    from mjx_khepera._src.reporting.results import (
        Average,
        Checks,
        ControllerRow,
        EvolutionSummary,
        FrontMember,
        Rate,
        Reading,
        RunRate,
        Summary,
        TestResults,
        Tests,
    )
    from mjx_khepera._src.sim import sensors
    from mjx_khepera._src.sim.arena import arena_boxes, compile_model, make_world, mjx_model, stack_worlds
    from mjx_khepera._src.sim.world_params import SECTIONS as WORLD_SECTIONS
    from mjx_khepera._src.sim.world_params import WorldParams
    from mjx_khepera._src.tasks import TASKS, Task, task_of
    from mjx_khepera._src.tasks import register as register_task
    from pde.algorithm import Algorithm

RESULT_TYPES = ("Summary", "TestResults", "Reading", "Tests", "Rate", "RunRate", "Average", "Checks",
                "EvolutionSummary", "FrontMember", "ControllerRow")  # fmt: skip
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
        "read_controllers": "mjx_khepera._src.reporting.csv_files",
        "check": "mjx_khepera._src.experiment.load",
        **dict.fromkeys(("make_world", "stack_worlds", "mjx_model", "compile_model", "arena_boxes"),
                        "mjx_khepera._src.sim.arena"),
        "WorldParams": "mjx_khepera._src.sim.world_params",
        "traced_names": "mjx_khepera._src.config.traced",
        "WORLD_SECTIONS": "mjx_khepera._src.sim.world_params:SECTIONS",
        "model_params": "mjx_khepera._src.episode.model_params",
        "param_ranks": "mjx_khepera._src.episode.model_params",
        "make_evaluator": "mjx_khepera._src.episode.rollout",
        "broadcast_batch": "mjx_khepera._src.episode.rollout",
        "make_tracer": "mjx_khepera._src.episode.trace",
        "task_of": "mjx_khepera._src.tasks",
        "NUM_OUTPUTS": "mjx_khepera._src.control.network",
        "benchmark": "mjx_khepera._src.cli.benchmark:main",
        "enable_compilation_cache": "mjx_khepera._src.compile_cache",
        "benchmark_markdown": "mjx_khepera._src.bench.outputs:markdown",
        "read_benchmark": "mjx_khepera._src.bench.result:read_bench",
        "BenchResult": "mjx_khepera._src.bench.result:BenchResult",
    },
    modules={
        "config": "mjx_khepera._src.config",
        "sensors": "mjx_khepera._src.sim.sensors",
        "braitenberg": "mjx_khepera._src.control.braitenberg",
        "plots": "mjx_khepera._src.reporting.plots",
        "report": "mjx_khepera._src.reporting.report",
        "published": "mjx_khepera._src.reporting.published",
        "retest": "mjx_khepera._src.experiment.retest",
    },
)  # fmt: skip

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
    # worlds, episodes and what a reader meets (the notebooks' needs)
    "BenchResult",
    "NUM_OUTPUTS",
    "WORLD_SECTIONS",
    "WorldParams",
    "arena_boxes",
    "benchmark",
    "benchmark_markdown",
    "braitenberg",
    "broadcast_batch",
    "check",
    "compile_model",
    "config",
    "enable_compilation_cache",
    "make_evaluator",
    "make_tracer",
    "make_world",
    "mjx_model",
    "model_params",
    "param_ranks",
    "plots",
    "published",
    "read_benchmark",
    "report",
    "retest",
    "sensors",
    "stack_worlds",
    "task_of",
    "traced_names",
    # the results (RESULT_TYPES)
    "Average",
    "Checks",
    "ControllerRow",
    "EvolutionSummary",
    "FrontMember",
    "Rate",
    "Reading",
    "RunRate",
    "Summary",
    "TestResults",
    "Tests",
]
