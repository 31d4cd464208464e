"""The benchmark's result, typed (`BenchResult`), and its JSON file: written by `bench_json` and read by
`read_bench` alone. The readers take the files of every earlier version of the benchmark: rows that do not name
their device (the device was named once, for the run), mode probes without their episode length, and the
crossover under its older key. MJX's ratios to the CPU rows and the crossover are computed from the rows, so
that they read the same from every file."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

from mjx_khepera._src.bench.parity_rows import Parity, parity_from_json, parity_json
from mjx_khepera._src.config import ConfigError
from mjx_khepera._src.config.serialise import from_dict

BACKENDS = ("mjx", "xla_cpu", "cpu")  # MJX on JAX's device, the same program on XLA:CPU, the C twin
CPU_BACKENDS = ("xla_cpu", "cpu")  # the rows MJX is measured against
PROBE_EPISODE_S = 4.096  # what the mode probe ran (64 control periods) before its files named it
DERIVED = ("ratios", "crossover", "crossover_batch")  # computed from the rows; crossover_batch: older files
# Each class lists its fields in the order the files of earlier versions wrote them (keyword-only, so that an
# optional field may come before a required one). A None field with a None default is left out of the file (a
# field that backend, or that run, does not have); any other None is written as null.


@dataclasses.dataclass(frozen=True, kw_only=True)
class Row:
    """One throughput measurement: `batch` worlds, one whole episode each, on one backend."""

    backend: str  # one of BACKENDS
    batch: int
    steps_per_s: float  # robot-steps (one physics step of one robot) a second
    compile_s: float
    run_s: float  # one episode of every world, the median of the steady calls (scaled to the full episode)
    first_call_s: float
    episode_s: float  # the episode measured (shorter than the full one where `scaled`)
    scaled: bool
    reps: int
    device: str | None = None  # MJX and XLA:CPU: the device kind (older files name it once, for the run)
    devices: int | None = None
    platform: str | None = None
    compile_concurrent: bool | None = None  # compiled beside the other programs (wall time under contention)
    threads: int | None = None  # the C twin: its workers and mode
    mode: str | None = None
    variant: str | None = None  # an MJX model-option variant: its name and overrides
    overrides: tuple[str, ...] | None = None
    # MJX and XLA:CPU: the kernels one control step launches, read from the compiled program (bench.kernels); older
    # files have none
    kernels_per_step: float | None = None
    robot_s_per_s: float  # simulated robot time a second

    @property
    def is_main(self) -> bool:
        return self.variant is None


@dataclasses.dataclass(frozen=True, kw_only=True)
class ModeProbe:
    """The C twin's mode probe: one mode's rate on a short episode (none where only one mode was asked for)."""

    mode: str
    batch: int
    episode_s: float = PROBE_EPISODE_S
    steps_per_s: float | None
    setup_s: float


@dataclasses.dataclass(frozen=True, kw_only=True)
class GenerationRow:
    """One generation of the experiment: `batch` episodes and the algorithm's step, per run."""

    batch: int
    compile_s: float
    first_call_s: float | None = None  # MJX's (the C twin's first call is its compile)
    run_s: float
    per_s: float | None = None
    paper_run_s: float | None = None  # with --paper-run: the whole experiment's generations, measured


@dataclasses.dataclass(frozen=True)
class Generations:
    """One generation on MJX and, beside the C twin, with the C twin's rollout (none with --skip-cpu)."""

    mjx: GenerationRow
    cpu: GenerationRow | None = None


@dataclasses.dataclass(frozen=True, kw_only=True)
class PaperExperiment:
    """The wall time of one whole experiment, measured (--paper-run) or compile + generations x a generation."""

    mjx: float
    mjx_estimate: float
    method: str
    cpu: float | None = None
    work: str


@dataclasses.dataclass(frozen=True)
class ExperimentSize:
    """The experiment whose generation the benchmark times: --runs x --members x --trials, --generations."""

    runs: int
    members: int
    trials: int
    generations: int


@dataclasses.dataclass(frozen=True)
class Settings:
    """The settings every row ran under."""

    behaviour: str
    timestep_s: float
    control_period_s: float
    substeps: int
    episode_s: float
    control_steps: int
    noise: bool
    solver: str
    solver_iterations: int
    ls_iterations_mjx: int
    ls_iterations_cpu: int | None  # none with --skip-cpu
    scan_unroll: int
    obstacles: int
    robot_step: str
    experiment: ExperimentSize


@dataclasses.dataclass(frozen=True)
class Compile:
    """How every program of the rows was compiled: concurrently or not, and the wall time of it all."""

    concurrent: bool
    wall_s: float


@dataclasses.dataclass(frozen=True)
class Ratio:
    """At one batch: MJX's rate over each CPU row's (`over`, by backend) and over the best one's."""

    batch: int
    best_cpu: str
    mjx_over_best_cpu: float
    over: dict[str, float]


@dataclasses.dataclass(frozen=True)
class Crossover:
    """Where MJX's rate first equals the best CPU row's: the batch, log-log interpolated between the measured
    batches that bracket it, or None; the verdict ("crossed", "mjx_faster_throughout", "cpu_faster_throughout",
    "mixed" or "not_measured"); the batches compared."""

    batch: float | None
    batches: tuple[int, ...]
    verdict: str


@dataclasses.dataclass(frozen=True, kw_only=True)
class BenchResult:
    """One benchmark run: where it ran, under which settings, every row, the generation and the parity."""

    device: str
    platform: str
    cpu: str
    cpu_threads: int
    cpu_count: int
    cpu_mode_probe: tuple[ModeProbe, ...] = ()  # none with --skip-cpu
    xla_cpu_devices: int = 0  # older files ran no XLA:CPU rows
    versions: dict[str, str | None]
    settings: Settings
    rows: tuple[Row, ...]
    compile: Compile
    generation: Generations
    paper_experiment_s: PaperExperiment
    parity: Parity | None = None  # none with --skip-cpu

    @property
    def named_rows(self) -> list[Row]:
        """The rows, each MJX row naming its device (files of older versions name it once, for the whole run)."""
        return [dataclasses.replace(r, device=self.device) if r.backend == "mjx" and r.device is None else r
                for r in self.rows]  # fmt: skip

    @property
    def main_rows(self) -> list[Row]:
        """The rows at the main settings."""
        return [r for r in self.named_rows if r.is_main]

    @property
    def variant_rows(self) -> list[Row]:
        """The rows of MJX model-option variants."""
        return [r for r in self.named_rows if not r.is_main]

    @property
    def ratios(self) -> list[Ratio]:
        """MJX's rate over the CPU rows', batch by batch (`ratios_of` the rows)."""
        return ratios_of(self.rows)

    @property
    def crossover(self) -> Crossover:
        """Where MJX overtakes the best CPU row (`crossover_of` the rows)."""
        return crossover_of(self.rows)


def ratios_of(rows: tuple[Row, ...] | list[Row]) -> list[Ratio]:
    """At each batch where MJX and a CPU row both ran: MJX's rate over each CPU row's and over the best one's."""
    rates: dict[str, dict[int, float]] = {}
    for r in (r for r in rows if r.is_main):
        rates.setdefault(r.backend, {})[r.batch] = r.steps_per_s
    mjx_rate, out = rates.get("mjx", {}), []
    for batch in sorted(mjx_rate):
        cpu_rates = {b: rates[b][batch] for b in CPU_BACKENDS if batch in rates.get(b, {})}
        if cpu_rates:
            best = max(cpu_rates, key=cpu_rates.get)
            over = {b: mjx_rate[batch] / rate for b, rate in cpu_rates.items()}
            out.append(Ratio(batch, best, over[best], over))
    return out


def crossover_of(rows: tuple[Row, ...] | list[Row]) -> Crossover:
    """Where MJX's rate first equals the best CPU row's (`Crossover`)."""
    compared = ratios_of(rows)
    batches = tuple(r.batch for r in compared)
    logs = [math.log(r.mjx_over_best_cpu) for r in compared]
    if not compared:
        return Crossover(None, batches, "not_measured")
    for (b0, r0), (b1, r1) in zip(zip(batches, logs), zip(batches[1:], logs[1:])):
        if r0 < 0 <= r1:
            batch = math.exp(math.log(b0) + (math.log(b1) - math.log(b0)) * -r0 / (r1 - r0))
            return Crossover(float(batch), batches, "crossed")
    if min(logs) >= 0 or max(logs) < 0:
        return Crossover(None, batches, "mjx_faster_throughout" if min(logs) >= 0 else "cpu_faster_throughout")
    return Crossover(None, batches, "mixed")  # MJX ahead at small batches and behind at large ones


def _plain(value: Any) -> Any:
    """A dataclass as its fields in order, a None field with a None default left out."""
    if dataclasses.is_dataclass(value):
        fields = dataclasses.fields(value)
        return {f.name: _plain(getattr(value, f.name)) for f in fields
                if getattr(value, f.name) is not None or f.default is not None}  # fmt: skip
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def _ratio_json(ratio: Ratio) -> dict:
    """A ratio as the file has it: MJX's rate over each CPU row as `mjx_over_BACKEND`."""
    return {"batch": ratio.batch, "best_cpu": ratio.best_cpu, "mjx_over_best_cpu": ratio.mjx_over_best_cpu,
            **{f"mjx_over_{b}": value for b, value in ratio.over.items()}}  # fmt: skip


def bench_json(result: BenchResult) -> dict:
    """The benchmark's JSON: every field in order, with the ratios and the crossover computed from the rows after
    `compile` (for a reader of the file; `read_bench` computes them again) and the parity as its own pair writes
    it ({} without one)."""
    data = {}
    for name, value in _plain(dataclasses.replace(result, parity=None)).items():
        data[name] = value
        if name == "compile":
            data |= {"ratios": [_ratio_json(r) for r in result.ratios], "crossover": _plain(result.crossover)}
    return data | {"parity": parity_json(result.parity)}


def bench_from_json(data: dict) -> BenchResult:
    """A benchmark JSON object of any version, typed and checked by the configs' own builder (`from_dict`)."""
    if not isinstance(data, dict) or "rows" not in data or "settings" not in data:
        raise ConfigError("not a throughput benchmark's result (it has no rows and settings)")
    kept = {k: v for k, v in data.items() if k not in DERIVED and k != "parity"}
    try:
        result = from_dict(BenchResult, kept, "benchmark")
        return dataclasses.replace(result, parity=parity_from_json(data.get("parity")))
    except TypeError as error:  # a field the file lacks: the builder checks types and unknown keys only
        raise ConfigError(f"benchmark: a field is missing ({error})") from None


def read_bench(path: Path | str) -> BenchResult:
    """A benchmark's FILE.json, typed; a ConfigError naming the file where it is not one."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as error:
        raise ConfigError(f"{path}: cannot be read as a benchmark's result ({error})") from None
    try:
        return bench_from_json(data)
    except ConfigError as error:
        raise ConfigError(f"{path}: {error}") from None
