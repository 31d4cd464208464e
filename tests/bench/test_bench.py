"""The throughput benchmark keeps working: `--quick` runs on 2 CPU cores and writes the promised JSON schema,
Markdown table and plot, with MJX, XLA:CPU and C twin rows and labelled lines on stdout; the crossover against the
best CPU row is interpolated where the ratio changes sign and said to be out of range where it does not; every
option documents itself; a large run without a GPU is announced."""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
from pathlib import Path

import pytest

from mjx_khepera._src.bench.measure import cpu_only_notice
from mjx_khepera._src.bench.outputs import crossover_sentence, log_ticks, markdown
from mjx_khepera._src.bench.result import Row, bench_from_json, bench_json, crossover_of, ratios_of, read_bench
from mjx_khepera._src.cli.benchmark import build_parser, main
from mjx_khepera._src.config import ConfigError
from mjx_khepera._src.files import clean


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "quick.json"
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert main(["--quick", "--out", str(out)]) == 0
    return out, json.loads(out.read_text()), printed.getvalue()


@pytest.mark.slow
def test_quick_writes_json_table_and_plot(quick):
    out, data, _ = quick
    result = read_bench(out)  # one C twin mode (its probe unmeasured): the file reads back
    assert result.cpu_mode_probe[0].steps_per_s is None and clean(bench_json(result)) == data
    text = out.with_suffix(".md").read_text()
    assert text.startswith("# Throughput") and "| XLA:CPU" in text and "| C twin" in text
    assert "Kernels a control step (the compiled loop body of MJX's rollout): " in text
    assert out.with_suffix(".png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.slow
def test_quick_json_schema(quick):
    _, result, _ = quick
    assert isinstance(result["device"], str) and result["cpu_threads"] >= 1 and result["xla_cpu_devices"] >= 1
    assert {"jax", "mujoco", "mujoco_mjx"} <= set(result["versions"])
    assert {"timestep_s", "control_period_s", "episode_s", "solver_iterations"} <= set(result["settings"])
    backends = {row["backend"] for row in result["rows"]}
    assert backends == {"mjx", "xla_cpu", "cpu"}
    for row in result["rows"]:
        assert isinstance(row["batch"], int) and row["steps_per_s"] > 0 and row["compile_s"] >= 0
        # a JAX row counts its control step's kernels from its own compiled program (none for the C twin)
        assert (row.get("kernels_per_step", 0) > 50) == (row["backend"] != "cpu"), row
    (ratio,) = result["ratios"]  # batch 30 ran on all three
    assert ratio["batch"] == 30 and ratio["best_cpu"] in ("xla_cpu", "cpu")
    assert ratio["mjx_over_best_cpu"] == pytest.approx(min(ratio["mjx_over_xla_cpu"], ratio["mjx_over_cpu"]))
    assert result["crossover"]["verdict"] in ("mjx_faster_throughout", "cpu_faster_throughout")
    assert set(result["paper_experiment_s"]) >= {"mjx", "cpu"}
    assert all(result["paper_experiment_s"][k] > 0 for k in ("mjx", "cpu"))
    assert result["generation"]["mjx"]["run_s"] > 0 and result["generation"]["cpu"]["run_s"] > 0
    paired = result["parity"]["paired"]
    assert paired["episodes"]["success_agreement"] == 1.0
    assert paired["trajectory"]["contact_free_max_position_m"] < 1e-4


@pytest.mark.slow
def test_quick_prints_labelled_lines(quick):
    *_, printed = quick
    lines = printed.strip().splitlines()
    assert lines and not any(line.lstrip().startswith(("{", "[")) or "NaN" in line for line in lines), printed
    for label in ("MJX (", "XLA:CPU (", "C twin (", "one generation with MJX", "wrote "):
        assert any(line.startswith(label) for line in lines), (label, printed)


def _rows(mjx, xla_cpu, cpu, batches=(30, 300, 3000)):
    rows = []
    for backend, rates in (("mjx", mjx), ("xla_cpu", xla_cpu), ("cpu", cpu)):
        common = {"backend": backend, "compile_s": 0.0, "run_s": 1.0, "first_call_s": 1.0, "episode_s": 60.0}
        common |= {"scaled": False, "reps": 1}
        rows += [Row(batch=b, steps_per_s=r, robot_s_per_s=r * 0.032, **common) for b, r in zip(batches, rates)]
    return rows


def test_crossover_interpolates_in_log_log_against_the_best_cpu_row():
    rows = _rows(mjx=(1.0, 10.0, 100.0), xla_cpu=(10.0, 10.0, 10.0), cpu=(5.0, 5.0, 5.0))
    assert crossover_of(rows).batch == pytest.approx(300.0) and crossover_of(rows).verdict == "crossed"
    best = [r.best_cpu for r in ratios_of(rows)]
    assert best == ["xla_cpu"] * 3 and ratios_of(rows)[2].over["cpu"] == pytest.approx(20.0)


def test_crossover_outside_the_measured_batches_is_said_so():
    rows = _rows(mjx=(20.0, 30.0, 40.0), xla_cpu=(10.0, 10.0, 10.0), cpu=(5.0, 5.0, 5.0))
    found = crossover_of(rows)
    assert found.batch is None and found.verdict == "mjx_faster_throughout"
    assert "below the measured batches (30, 300, 3 000): MJX is faster" in crossover_sentence(found)
    slower = crossover_of(_rows(mjx=(1.0, 2.0, 3.0), xla_cpu=(10.0,) * 3, cpu=(5.0,) * 3))
    assert slower.batch is None and slower.verdict == "cpu_faster_throughout"
    assert "above the measured batches" in crossover_sentence(slower)


def test_every_option_has_help_and_its_default_is_shown():
    parser = build_parser()
    for action in parser._actions:
        if action.option_strings and action.dest != "help":
            assert action.help, action.dest
    text = " ".join(parser.format_help().split())  # as wrapped at any width
    assert "(default: 300,3000,30000,100000)" in text and "(default: 60.0)" in text
    assert "None" not in text and parser.description.splitlines()[0].endswith(".")


def test_a_large_run_without_a_gpu_is_announced_and_a_quick_one_is_not():
    parser = build_parser()
    full = parser.parse_args(["--out", "b.json"])
    full.xla_cpu_batches = full.cpu_batches
    notice = cpu_only_notice(full)
    assert notice is not None and "100 000" in notice and "--quick" in notice
    small = parser.parse_args(["--out", "b.json", "--batches", "30", "--cpu-batches", "30", "--episode-s", "1.28"])
    small.xla_cpu_batches = small.cpu_batches
    assert cpu_only_notice(small) is None
    quick = parser.parse_args(["--out", "b.json", "--quick"])
    quick.xla_cpu_batches = quick.cpu_batches
    assert cpu_only_notice(quick) is None


BENCHMARKS = Path(__file__).parents[2] / "benchmarks"
OLDER_FILE = Path(__file__).parent / "data" / "h100_2026-12-16.json"


def test_markdown_reads_a_file_of_the_previous_version():
    """The first H100 run's file (2026-12-16, kept as a test's data) predates the XLA:CPU rows and names the device
    once: the table still reads it, each MJX row under the run's device."""
    text = markdown(read_bench(OLDER_FILE))
    assert "| C twin" in text and "Crossover" in text and "JAX default device" not in text


@pytest.mark.parametrize("name", ["h100", "h200", "h200_mjx_written_out"])
def test_the_committed_result_regenerates_its_table_and_file(name):
    result = read_bench(BENCHMARKS / f"{name}.json")
    assert markdown(result) == (BENCHMARKS / f"{name}.md").read_text(encoding="utf-8")
    committed = json.loads((BENCHMARKS / f"{name}.json").read_text(encoding="utf-8"))
    assert clean(bench_json(result)) == committed  # the same keys and values (a C twin row lists its own order)
    assert list(clean(bench_json(result))) == list(committed)


def test_an_older_file_keeps_its_keys_and_gains_the_newer_ones():
    old = json.loads(OLDER_FILE.read_text(encoding="utf-8"))
    again = clean(bench_json(read_bench(OLDER_FILE)))
    assert set(again) == set(old) - {"crossover_batch"} | {"crossover", "xla_cpu_devices"}
    assert [set(r) for r in again["rows"]] == [set(r) for r in old["rows"]]
    assert all(set(p) == set(q) | {"episode_s"} for p, q in zip(again["cpu_mode_probe"], old["cpu_mode_probe"]))


def test_a_run_without_the_c_twin_writes_a_file_that_reads_back():
    result = read_bench(BENCHMARKS / "h200.json")
    settings = dataclasses.replace(result.settings, ls_iterations_cpu=None)
    alone = dataclasses.replace(result, settings=settings, parity=None, cpu_mode_probe=(), cpu_threads=0,
                                rows=tuple(r for r in result.rows if r.backend == "mjx"),
                                generation=dataclasses.replace(result.generation, cpu=None))  # fmt: skip
    data = json.loads(json.dumps(clean(bench_json(alone))))
    assert data["settings"]["ls_iterations_cpu"] is None and data["crossover"]["batch"] is None
    assert bench_from_json(data) == alone and "Parity: not measured" in markdown(alone)


def test_a_file_that_is_no_benchmark_is_refused_in_one_line(tmp_path):
    other = tmp_path / "levers.json"
    other.write_text('{"variants": []}')
    with pytest.raises(ConfigError, match=r"levers.json: not a throughput benchmark's result"):
        read_bench(other)
    data = json.loads((BENCHMARKS / "h200.json").read_text())
    data["rows"][0]["steps_per_s"] = "fast"
    other.write_text(json.dumps(data))
    with pytest.raises(ConfigError, match=r"benchmark.rows\[0\].steps_per_s: expected a number"):
        read_bench(other)
    data["rows"][0]["steps_per_s"] = 1.0
    del data["compile"]
    other.write_text(json.dumps(data))
    with pytest.raises(ConfigError, match=r"levers.json: benchmark: a field is missing \(.*'compile'"):
        read_bench(other)


def test_an_existing_result_is_kept_unless_overwrite_is_asked_for(tmp_path, capsys):
    out = tmp_path / "b.json"
    out.write_text("{}")
    with pytest.raises(SystemExit) as stop:
        main(["--quick", "--out", str(out)])
    assert stop.value.code == 2 and "--overwrite" in capsys.readouterr().err and out.read_text() == "{}"


@pytest.mark.parametrize("values", [(1.0, 4.38), (0.9, 1.3), (2.1e5, 3.5e5), (1e3, 2.3e8)])
def test_a_log_axis_labels_enough_ticks_to_read_every_point(values):
    ticks = log_ticks(list(values))
    assert ticks[0] <= min(values) and ticks[-1] >= max(values)  # every point between two labels
    assert 2 <= len(ticks) <= 8 and (len(ticks) >= 3 or max(values) / min(values) < 1.6), ticks


def test_bench_without_out_prints_its_table():
    assert build_parser().parse_args(["--quick"]).out is None
