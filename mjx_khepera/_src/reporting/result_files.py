"""Every result file, written and read here alone: summary.json (`write_summary`, `read_summary`), replay.json (the
tests' tables again, `write_results`), controllers.csv, generations.csv and the paper command's summary.json.
Everywhere else a result is a typed value (`reporting.results`); no other module names a result file's keys.

summary.json is versioned: FORMAT, recorded under `provenance`. A summary without the record is read by its
content: format 2 has `protocol` and `readings` (every reading's tables); format 1, the earlier runs', has the
headline reading alone (its `tests_population` table, which nothing reads, is passed over), and its first version
neither `checks`, `validity` nor `provenance`. Every committed summary under results/ reads (tests/reporting).
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from mjx_khepera._src.config import ConfigError, ExperimentConfig, to_dict, with_defaults
from mjx_khepera._src.files import clean, json_fault, load_json, parse_json, write_json
from mjx_khepera._src.reporting.results import (
    Average,
    Checks,
    EvolutionSummary,
    FrontMember,
    Protocol,
    Provenance,
    Rate,
    Reading,
    Robustness,
    RunEvolution,
    RunRate,
    Spread,
    Summary,
    SweepRow,
    TestResults,
    Tests,
    Timing,
    Validity,
)

FORMAT = 2  # summary.json's format (1: before every reading was recorded)
TIMING = ("compile_s", "generation_s", "evolution_s", "tests_s", "total_s", "device")


# --- summary.json --------------------------------------------------------------------------------------------------


def write_summary(path: str | Path, summary: Summary) -> Path:
    return write_json(path, summary_json(summary), compact=True)


def read_summary(path: str | Path) -> Summary:
    """A run's summary.json, given as the file or the run's folder, or a ConfigError naming the file and what is
    wrong with it."""
    path = Path(path)
    if path.is_dir():
        if not (path / "summary.json").is_file():
            raise ConfigError(f"{path}: no summary.json there (not a finished run's folder)")
        path = path / "summary.json"
    if not path.is_file():
        raise ConfigError(f"{path} not found (a finished run's folder, or its summary.json)")
    try:
        data = load_json(path)
    except ValueError as error:
        raise ConfigError(f"{path}: {json_fault(error)}") from None
    if not isinstance(data, dict) or not {"behaviour", "config", "evolution", "tests"} <= set(data):
        raise ConfigError(f"{path}: not a run's summary (it lacks behaviour, config, evolution or tests)")
    try:
        return summary_from_json(data)
    except (KeyError, TypeError, ValueError, AttributeError) as error:
        raise ConfigError(
            f"{path}: lacks what a run's summary holds ({type(error).__name__}: {error}); written by another version?"
        ) from None


def summary_json(s: Summary) -> dict:
    """The summary as summary.json holds it (format FORMAT), in its order."""
    out = {"behaviour": s.behaviour, "config": clean(to_dict(s.config)), "protocol": _protocol_json(s.protocol)}
    out |= {"evolution": _evolution_json(s.evolution), **results_json(s.results)}
    out |= {"diverged": {"evolution_member_evaluations": s.diverged_in_evolution}, "timing": _timing_json(s.timing)}
    out |= {"provenance": _provenance_json(s.provenance), "validity": _validity_json(s.validity)}
    if s.sweep is not None:
        out["sweep"] = [_sweep_row_json(row) for row in s.sweep]
    return {key: value for key, value in out.items() if value is not None}


def summary_from_json(data: Mapping) -> Summary:
    """The summary of summary.json's data, of any format."""
    return Summary(
        behaviour=data["behaviour"],
        config=_config(data["config"]),
        protocol=_protocol(data["protocol"]) if "protocol" in data else None,
        evolution=_evolution(data["evolution"]),
        results=results_from_json(data),
        diverged_in_evolution=data["diverged"]["evolution_member_evaluations"],
        timing=_timing(data["timing"]),
        provenance=_provenance(data["provenance"]) if data.get("provenance") else None,
        validity=_validity(data["validity"]) if "validity" in data else None,
        sweep=tuple(_sweep_row(row) for row in data["sweep"]) if data.get("sweep") else None,
    )


def _config(data: Mapping) -> ExperimentConfig:
    """A summary's config, over today's defaults (a setting added since it was written takes its default)."""
    try:
        return with_defaults(dict(data))
    except ConfigError as error:
        raise ValueError(f"its config: {error}") from None


def format_of(data: Mapping) -> int:
    """The format a summary's data is written in: its record, else read from what it holds."""
    recorded = (data.get("provenance") or {}).get("format")
    return recorded if recorded is not None else 2 if "readings" in data else 1


# --- the tests' tables (summary.json's middle, and replay.json) ---------------------------------------------------


def results_json(r: TestResults) -> dict:
    out = {
        "readings": {name: _reading_json(reading) for name, reading in r.readings.items()},
        "tests": _tests_json(r.tests),
        "robustness": _robustness_json(r.robustness),
        "checks": _checks_json(r.checks) if r.checks is not None else None,
    }
    if r.robustness_by_variant is not None:
        out["robustness_by_variant"] = [_robustness_json(table) for table in r.robustness_by_variant]
    return {key: value for key, value in out.items() if value is not None}


def results_from_json(data: Mapping) -> TestResults:
    readings = data.get("readings", {}) if format_of(data) >= 2 else {}
    by_variant = data.get("robustness_by_variant")
    return TestResults(
        readings={name: _reading(reading) for name, reading in readings.items()},
        tests=_tests(data["tests"]),
        robustness=_robustness(data.get("robustness", {})),
        checks=_checks(data["checks"]) if "checks" in data else None,
        robustness_by_variant=tuple(_robustness(t) for t in by_variant) if by_variant is not None else None,
    )


def write_results(path: str | Path, results: TestResults, replayed: Mapping | None = None) -> Path:
    """replay.json: the tests' tables of a replay, as summary.json holds them, and which run it replayed
    (`replayed`: its folder, its summary.json's SHA-256, its git commit and model code)."""
    return write_json(path, ({"replayed": dict(replayed)} if replayed else {}) | results_json(results), compact=True)


def run_identity(folder: str | Path) -> dict:
    """What names a finished run for a replay of it: its folder, the SHA-256 of its summary.json (a new run there
    has another), and the commit and model code that made it."""
    path = Path(folder) / "summary.json"
    data = path.read_bytes()
    try:
        provenance = parse_json(data).get("provenance") or {}
    except (ValueError, AttributeError):  # read_summary names what is wrong with it
        provenance = {}
    return {
        "run": str(folder),
        "summary_sha256": hashlib.sha256(data).hexdigest(),
        "git_commit": provenance.get("git_commit"),
        "model_code": provenance.get("model_code"),
    }


def _rate_json(rate: Rate) -> dict:
    out = {"success_rate": rate.success_rate, "time_taken_s": rate.time_taken_s, "episodes": rate.episodes}
    out |= {"successes": rate.successes, "diverged": rate.diverged}
    if rate.period_s is not None:  # a moving source's spot: its time inside is counted over the whole episode
        return out | {"period_s": list(rate.period_s)}
    return out | {"stayed_rate": rate.stayed_rate}


def _rate(data: Mapping) -> Rate:
    period = data.get("period_s")
    return Rate(
        success_rate=data["success_rate"],
        time_taken_s=data["time_taken_s"],
        episodes=data["episodes"],
        successes=data["successes"],
        diverged=data["diverged"],
        stayed_rate=data.get("stayed_rate"),
        period_s=tuple(period) if period is not None else None,
    )


def _run_rate_json(row: RunRate) -> dict:
    return {"run": row.run, "controllers": row.controllers, **_rate_json(row.rate)}


def _run_rate(data: Mapping) -> RunRate:
    return RunRate(data["run"], data["controllers"], _rate(data))


def _average_json(average: Average) -> dict:
    return {"success_rate": average.success_rate, "time_taken_s": average.time_taken_s}


def _average(data: Mapping) -> Average:
    return Average(data["success_rate"], data["time_taken_s"])


def _robustness_json(table: Robustness) -> dict:
    return {family: {name: _rate_json(rate) for name, rate in rows.items()} for family, rows in table.items()}


def _robustness(data: Mapping) -> Robustness:
    return {family: {name: _rate(rate) for name, rate in rows.items()} for family, rows in data.items()}


def _reading_json(r: Reading) -> dict:
    return {
        "controllers": r.controllers,
        "controllers_per_run": list(r.controllers_per_run),
        "trials": [_run_rate_json(row) for row in r.trials],
        "average": _average_json(r.average),
        "episodes": r.episodes,
        "diverged": r.diverged,
        "robustness": _robustness_json(r.robustness),
        "robustness_by_run": [_robustness_json(table) for table in r.robustness_by_run],
    }


def _reading(data: Mapping) -> Reading:
    return Reading(
        controllers=data["controllers"],
        controllers_per_run=tuple(data["controllers_per_run"]),
        trials=tuple(_run_rate(row) for row in data["trials"]),
        average=_average(data["average"]),
        episodes=data["episodes"],
        diverged=data["diverged"],
        robustness=_robustness(data["robustness"]),
        robustness_by_run=tuple(_robustness(table) for table in data["robustness_by_run"]),
    )


def _tests_json(t: Tests) -> dict:
    out = {"trials": [_run_rate_json(row) for row in t.trials], "average": _average_json(t.average)}
    return out | ({"episodes": t.episodes, "diverged": t.diverged} if t.episodes is not None else {})


def _tests(data: Mapping) -> Tests:
    trials = tuple(_run_rate(row) for row in data["trials"])
    return Tests(trials, _average(data["average"]), data.get("episodes"), data.get("diverged"))


def _checks_json(c: Checks) -> dict:
    return {
        "test_episodes": c.test_episodes,
        "diverged_test_episodes": c.diverged_test_episodes,
        "max_penetration_m": c.max_penetration_m,
        "penetration_sampled_every_steps": c.penetration_sampled_every_steps,
    }


def _checks(data: Mapping) -> Checks:
    names = ("test_episodes", "diverged_test_episodes", "max_penetration_m", "penetration_sampled_every_steps")
    return Checks(*(data[name] for name in names))


# --- the rest of summary.json ----------------------------------------------------------------------------------


def _member_json(m: FrontMember) -> dict:
    where = {"member": m.member} if m.run is None else {"run": m.run, "member": m.member}
    return {"fitness": m.fitness, "hidden": m.hidden, **where}


def _member(data: Mapping) -> FrontMember:
    return FrontMember(data["fitness"], data["hidden"], data["member"], data.get("run"))


def _evolution_json(e: EvolutionSummary) -> dict:
    runs = [
        {"seed": r.seed, "front": [_member_json(m) for m in r.front], "hypervolume": list(r.hypervolume)}
        for r in e.runs
    ]
    return {"runs": runs, "global_front": [_member_json(m) for m in e.global_front]}


def _evolution(data: Mapping) -> EvolutionSummary:
    runs = tuple(
        RunEvolution(r["seed"], tuple(_member(m) for m in r["front"]), tuple(r["hypervolume"])) for r in data["runs"]
    )
    return EvolutionSummary(runs, tuple(_member(m) for m in data["global_front"]))


def _protocol_json(p: Protocol | None) -> dict | None:
    if p is None:
        return None
    return {"seeds": p.seeds, "selection_seeds": list(p.selection_seeds), "run_seeds": list(p.run_seeds)}


def _protocol(data: Mapping) -> Protocol:
    return Protocol(data["seeds"], tuple(data["selection_seeds"]), tuple(data["run_seeds"]))


def _timing_json(t: Timing) -> dict:
    """`sittings` only for a resumed run: a run of one sitting reads the same as those written before it was kept."""
    resumed = {"sittings": t.sittings} if t.sittings > 1 else {}
    return {name: getattr(t, name) for name in TIMING} | resumed | dict(t.compiles)


def _timing(data: Mapping) -> Timing:
    """No `sittings`: one sitting (or, in summaries written before it was kept, the last sitting's seconds only)."""
    known = (*TIMING, "sittings")
    return Timing(
        *(data[name] for name in TIMING),
        sittings=data.get("sittings", 1),
        compiles={k: v for k, v in data.items() if k not in known},
    )


def _provenance_json(p: Provenance | None) -> dict | None:
    if p is None:
        return None
    code = {} if p.model_code is None else {"model_code": p.model_code}
    flags = {} if p.xla_flags is None else {"xla_flags": p.xla_flags}
    return {"versions": dict(p.versions), "git_commit": p.git_commit, **code, **flags, "format": FORMAT}


def _provenance(data: Mapping) -> Provenance:
    return Provenance(data["versions"], data["git_commit"], data.get("model_code"), data.get("xla_flags"))


def _validity_json(v: Validity | None) -> dict | None:
    if v is None:
        return None
    out = {"valid": v.valid, "reasons": list(v.reasons)}
    return out | ({"penetration_bound_m": v.penetration_bound_m} if v.penetration_bound_m is not None else {})


def _validity(data: Mapping) -> Validity:
    return Validity(data["valid"], tuple(data["reasons"]), data.get("penetration_bound_m"))


SPREAD = ("mean", "sd", "min", "max", "n")


def _spread_json(s: Spread) -> dict:
    return {name: getattr(s, name) for name in SPREAD}


def _spread(data: Mapping) -> Spread:
    return Spread(*(data[name] for name in SPREAD))


SWEEP_SPREADS = ("success_rate", "time_taken_s", "fittest_hidden", "fittest_fitness")


def _sweep_row_json(row: SweepRow) -> dict:
    spreads = {name: _spread_json(getattr(row, name)) for name in SWEEP_SPREADS}
    return {"overrides": dict(row.overrides), "runs": list(row.runs), **spreads,
            "global_front_hidden": list(row.global_front_hidden)}  # fmt: skip


def _sweep_row(data: Mapping) -> SweepRow:
    spreads = {name: _spread(data[name]) for name in SWEEP_SPREADS}
    return SweepRow(data["overrides"], tuple(data["runs"]), **spreads,
                    global_front_hidden=tuple(data["global_front_hidden"]))  # fmt: skip


# --- the paper command's summary.json ---------------------------------------------------------------------------


def write_paper_summary(path: str | Path, wall_s: float, experiments: Mapping[str, tuple[Summary, Path]]) -> Path:
    """The paper command's index: its wall time and each experiment's headline (folder relative to `path`'s)."""
    lines = {behaviour: _headline_json(s, folder) for behaviour, (s, folder) in experiments.items()}
    return write_json(path, {"wall_s": wall_s, "experiments": lines}, compact=True)


def _headline_json(s: Summary, folder: Path) -> dict[str, Any]:
    return {
        "folder": str(folder),
        "protocol": _protocol_json(s.protocol),
        "reading": s.reading,
        "tests_average": _average_json(s.tests.average),
        "global_front_hidden": [g.hidden for g in s.evolution.global_front],
        "timing": _timing_json(s.timing),
        "valid": s.validity.valid if s.validity is not None else True,
    }
