"""A run's results are typed values written and read in one place (`reporting.result_files`): every committed
summary.json and controllers.csv reads, the current format round-trips byte for byte, and no other module looks a
result up by its key."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from mjx_khepera._src.config import ConfigError, to_dict, with_defaults
from mjx_khepera._src.files import clean
from mjx_khepera._src.reporting.csv_files import read_controllers, write_controllers
from mjx_khepera._src.reporting.result_files import format_of, read_summary, summary_json

ROOT = Path(__file__).parents[2]
# Every committed run's summary, and one of format 1 (an earlier model's run, kept in the repository's history at
# 47b6607:results/baselines/earlier/rf_localization_es) so that reading it stays tested.
FORMAT_1 = Path(__file__).parent / "data" / "summary_format1.json"
SUMMARIES = sorted(p for p in (ROOT / "results").rglob("summary.json") if p.parent.name != "paper") + [FORMAT_1]
# The keys of summary.json's results: `x["success_rate"]` in another module would read the file's structure
# rather than the typed value.
RESULT_KEYS = (
    "success_rate", "time_taken_s", "stayed_rate", "successes", "episodes", "diverged", "trials", "average",
    "readings", "robustness", "robustness_by_run", "robustness_by_variant", "checks", "evolution", "global_front",
    "front", "hypervolume", "protocol", "validity", "timing", "tests", "run_seeds", "controllers_per_run",
    "max_penetration_m", "test_episodes", "sweep", "provenance", "best_fitness", "front_size",
    # the throughput benchmark's (bench.result)
    "steps_per_s", "robot_s_per_s", "cpu_mode_probe", "paper_experiment_s", "mjx_over_best_cpu", "best_cpu",
    "compile_concurrent", "ls_iterations_mjx", "ls_iterations_cpu", "xla_cpu_devices",
)  # fmt: skip
LOOKUP = re.compile(r"\[\s*[\"'](" + "|".join(RESULT_KEYS) + r")[\"']\s*\]")
OTHER_FORMATS = (
    "mjx_khepera/_src/reporting/result_files.py",  # summary.json's pair, which names them
    "mjx_khepera/_src/reporting/csv_files.py",  # the CSV files' pair, whose columns some are
)


def test_every_committed_summary_reads_and_the_current_format_round_trips():
    assert len(SUMMARIES) >= 20
    formats = set()
    for path in SUMMARIES:
        data = json.loads(path.read_text(encoding="utf-8"))
        summary = read_summary(path)
        assert summary.behaviour == data["behaviour"] and summary.tests.trials, path
        formats.add(format_of(data))
        if format_of(data) == 2:
            again = clean(summary_json(summary))
            assert again["provenance"].pop("format") == 2
            data["provenance"].pop("format", None)  # recorded since format 2's first files were written
            data["config"] = clean(to_dict(with_defaults(data["config"])))  # settings added since: their defaults
            assert json.dumps(again) == json.dumps(data), path  # the same keys, in the same order, the same values
    assert formats == {1, 2}


def test_the_paper_commands_index_is_not_read_as_a_runs_summary():
    with pytest.raises(ConfigError, match="not a run's summary"):
        read_summary(ROOT / "results" / "paper" / "summary.json")


def test_every_committed_controllers_csv_reads_and_writes_back_byte_for_byte(tmp_path):
    tables = sorted((ROOT / "results").rglob("controllers.csv"))
    assert tables
    for path in tables:
        rows = read_controllers(path)
        assert rows and all(r.episodes.keys() == r.successes.keys() for r in rows), path
        write_controllers(tmp_path / "again.csv", rows)
        assert (tmp_path / "again.csv").read_bytes() == path.read_bytes(), path


def test_no_module_looks_a_result_up_by_its_key():
    found = []
    for path in sorted([*(ROOT / "mjx_khepera").rglob("*.py"), *(ROOT / "analysis").rglob("*.py")]):
        name = path.relative_to(ROOT).as_posix()
        if name.startswith(OTHER_FORMATS):
            continue
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
            if LOOKUP.search(line):
                found.append(f"{name}:{number}: {line.strip()}")
    assert not found, "\n".join(found)
