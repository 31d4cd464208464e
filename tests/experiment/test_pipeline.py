"""The experiment command end to end on configs/smoke.yaml: files, schema, invariants, resume == uninterrupted, and
several generations per device call == one.

The runs share one process, so they share compiled functions (evolve.make_generation and
rollout.make_evaluator are cached per config): the suite pays for one set of compiles.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import subprocess
import sys
import zipfile
from pathlib import Path

import jax
import numpy as np
import pytest

from mjx_khepera._src import provenance
from mjx_khepera._src.config import ConfigError
from mjx_khepera._src.evolution import checkpoint
from mjx_khepera._src.experiment import load_experiment
from mjx_khepera._src.experiment.outdir import CHECKPOINT
from mjx_khepera._src.experiment.pipeline import run_experiment
from mjx_khepera._src.experiment.records import load_genome
from mjx_khepera._src.files import TEMPORARY
from mjx_khepera._src.reporting.csv_files import read_controllers
from mjx_khepera._src.reporting.landscape_results import HandWiredCeiling
from mjx_khepera._src.reporting.result_files import read_summary
from pde import nondominated_mask

SMOKE = Path(__file__).parents[2] / "configs" / "smoke.yaml"
FILES = (
    "summary.json",
    "generations.csv",
    "genomes.npz",
    "report.md",
    "config.json",
    "fronts.png",
    "hypervolume.png",
    "paths_tests.png",
    "paths_start_positions.png",
    "paths_obstacles.png",
    "paths_moving_source.png",
    "controllers.csv",
    "tested_sets.png",
)


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    cfg = load_experiment(SMOKE)
    out = tmp_path_factory.mktemp("smoke")
    jax.clear_caches()  # so the run counts every program it needs (compiled, or loaded from the disk cache)
    return cfg, out, run_experiment(cfg, out, progress=False)


def without_timing(summary):
    return dataclasses.replace(summary, timing=None)


def raw(out: Path) -> dict:
    """summary.json as plain data, to write a changed copy (another folder's, as a test needs it)."""
    return json.loads((out / "summary.json").read_text())


def test_an_experiment_needs_a_handful_of_programs(smoke):
    """Eager work outside the compiled programs is in them or in numpy: the smoke run's evolution and tests need
    24 programs (271 before), each compiled or loaded once."""
    assert smoke[2].timing.compiles["programs"] <= 25, smoke[2].timing.compiles


def test_the_api_keeps_its_programs_on_disk_as_the_commands_do(smoke):
    """run_experiment turns the compilation cache on by default: the run's programs went to it or came from it."""
    assert smoke[2].timing.compiles["cache"] in ("cold", "partial", "warm"), smoke[2].timing.compiles


def test_smoke_writes_every_file(smoke):
    _, out, _ = smoke
    for name in FILES:
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    assert json.loads((out / "summary.json").read_text())["behaviour"] == "rf_localization"


def test_summary_schema_and_invariants(smoke):
    cfg, out, summary = smoke
    runs = summary.evolution.runs
    assert len(runs) == cfg.optimiser.repeats and [r.seed for r in runs] == [0, 1]
    for run in runs:
        assert len(run.hypervolume) == cfg.optimiser.generations
        points = np.array([[-p.fitness, p.hidden] for p in run.front])
        assert len(points) >= 1 and nondominated_mask(points).all()
        assert all(1 <= p.hidden <= cfg.env.controller.num_hidden for p in run.front)
    pool = np.array([[-p.fitness, p.hidden] for p in summary.evolution.global_front])
    assert nondominated_mask(pool).all()
    tables = [*(t.rate for t in summary.tests.trials), summary.tests.average]
    for family in summary.robustness.values():
        tables += list(family.values())
    for row in tables:
        assert 0.0 <= row.success_rate <= 100.0
        assert row.time_taken_s is None or 0.0 <= row.time_taken_s <= 2 * 3.2 + 1e-6
    assert set(summary.robustness) == {"start_positions", "obstacles", "moving_source"}
    assert set(summary.robustness["obstacles"]) == {"original", "X+0.05", "X-0.05", "Z+0.05", "Z-0.05"}
    assert summary.timing.device and summary.timing.total_s > 0
    assert read_summary(out / "summary.json") == summary  # summary.json holds the summary, whole


def test_summary_json_keeps_its_keys_in_their_order(smoke):
    _, out, _ = smoke
    data = raw(out)
    assert list(data) == ["behaviour", "config", "protocol", "evolution", "readings", "tests", "robustness", "checks",
                          "diverged", "timing", "provenance", "validity"]  # fmt: skip
    assert data["provenance"]["format"] == 2
    assert data["provenance"]["model_code"] == provenance.model_code()  # names the code, whatever git says
    assert data["provenance"]["xla_flags"] == provenance.xla_flags()  # and the XLA flags it was compiled under
    assert list(data["tests"]["trials"][0]) == ["run", "controllers", "success_rate", "time_taken_s", "episodes",
                                                "successes", "diverged", "stayed_rate"]  # fmt: skip


def test_every_reading_is_a_subset_of_the_same_tested_episodes(smoke):
    cfg, out, summary = smoke
    readings, trials = summary.readings, cfg.evaluation.test_trials
    assert set(readings) == {"front", "paper", "population"}
    population = readings["population"]
    assert population.controllers_per_run == (cfg.optimiser.population,) * cfg.optimiser.repeats
    for name, r in readings.items():
        assert len(r.trials) == cfg.optimiser.repeats and [t.run for t in r.trials] == [1, 2]
        assert all(t.rate.episodes == t.controllers * trials for t in r.trials), name
        assert r.controllers <= population.controllers and 1 <= min(r.controllers_per_run)
        assert set(r.robustness) == set(summary.robustness) and len(r.robustness_by_run) == 2
    assert summary.tests.trials == readings[cfg.evaluation.test_controllers].trials  # the headline
    rows = read_controllers(out / "controllers.csv")
    assert len(rows) == population.controllers
    for name, r in readings.items():
        mine = [row for row in rows if row.readings[name]]
        assert len(mine) == r.controllers
        assert sum(row.successes["tests"] for row in mine) == sum(t.rate.successes for t in r.trials)
    assert (summary.protocol.seeds, summary.protocol.run_seeds) == ("selection", (0, 1))
    assert summary.protocol.selection_seeds == (0, 999)


def test_controllers_csv_counts_every_test_family_the_moving_source_too(smoke):
    cfg, out, summary = smoke
    rows = read_controllers(out / "controllers.csv")
    spots = cfg.evaluation.robustness_trials * len(cfg.evaluation.moving_source)  # Table 8: an episode per spot
    assert all(r.episodes["moving_source"] == spots for r in rows)
    moving = summary.readings["paper"].robustness["moving_source"]
    mine = [r for r in rows if r.readings["paper"]]
    assert sum(r.successes["moving_source"] for r in mine) == sum(v.successes for v in moving.values())


def test_heldout_table_refuses_selection_seeds(smoke, tmp_path):
    from mjx_khepera._src.cli.heldout import main

    _, out, _ = smoke
    assert main([str(out), "--out", str(tmp_path / "h.md")]) == 2
    assert not (tmp_path / "h.md").exists()


def test_heldout_table_judges_each_run_by_its_recorded_checks(smoke, tmp_path, capsys):
    """A run deeper in a wall than the current bound is refused, whatever its summary.json says; one that an
    earlier bound rejected (3 mm, fixed) but the current one allows (two steps' advance, 5.6 mm) is pooled."""
    import shutil

    from mjx_khepera._src.cli.heldout import main

    _, out, _ = smoke
    summary = raw(out)
    for name, depth, earlier in (
        ("deep", 6.0e-3, {"valid": True, "reasons": []}),
        ("earlier_bound", 3.2e-3, {"valid": False, "reasons": ["3.2 mm (3 mm allowed)"]}),
    ):
        folder = tmp_path / name
        shutil.copytree(out, folder)
        checks = {**summary["checks"], "max_penetration_m": depth}
        relabelled = {**summary, "protocol": {**summary["protocol"], "seeds": "held-out"}, "validity": earlier,
                      "checks": checks}  # fmt: skip
        (folder / "summary.json").write_text(json.dumps(relabelled))
    assert main([str(tmp_path / "deep"), "--out", str(tmp_path / "h.md")]) == 3  # left out: nothing to pool
    assert "6.00 mm into a wall" in capsys.readouterr().err and not (tmp_path / "h.md").exists()
    assert main([str(tmp_path / "earlier_bound"), "--out", str(tmp_path / "h.md")]) == 0
    assert (tmp_path / "h.md").is_file()


def test_the_paper_report_gathers_the_experiments_tables(smoke, tmp_path):
    from mjx_khepera._src.reporting.paper_report import write_paper_report

    _, out, summary = smoke
    ceiling = HandWiredCeiling("wall follower", "hand-wired", 0.5, 98.4, None, 48.0, episodes=64, seed=0)
    write_paper_report(tmp_path / "paper", {"rf_localization": out}, wall_s=12.5, ceilings={"rf_localization": ceiling})
    text = (tmp_path / "paper" / "report.md").read_text()
    assert "Both experiments in 12 s" in text
    tests_at, ceiling_at = text.index("Testing in the evolution environment"), text.index("Hand-wired ceiling")
    assert tests_at < ceiling_at < text.index("three readings")  # beside the tests
    assert "wall follower" in text and "success 98.4 %" in text
    for words in ("Table 4", "three readings", "Table 6", "Table 7", "Table 8", "Seeds: selection"):
        assert words in text, words
    linked = [line.split("](")[1].rstrip(")") for line in text.splitlines() if line.startswith("![")]
    assert linked and all((tmp_path / "paper" / path).is_file() for path in linked)
    saved = json.loads((tmp_path / "paper" / "summary.json").read_text())
    assert saved["wall_s"] == 12.5
    assert saved["experiments"]["rf_localization"]["tests_average"] == raw(out)["tests"]["average"]


def test_heldout_tables_pool_the_runs_of_held_out_folders(smoke, tmp_path):
    import shutil

    from mjx_khepera._src.cli.heldout import main

    _, out, typed = smoke
    summary = raw(out)
    relabelled = {**summary, "protocol": {**summary["protocol"], "seeds": "held-out"}}  # as a seed-2000 run says
    folders = [tmp_path / "held_out", tmp_path / "held_out_again"]  # two folders (one run given twice is refused)
    for folder in folders:
        shutil.copytree(out, folder)
        (folder / "summary.json").write_text(json.dumps(relabelled))
    assert main([*map(str, folders), "--out", str(tmp_path / "h.md")]) == 0
    data = json.loads((tmp_path / "h.json").read_text())["rf_localization"]
    assert set(data) == {"front", "paper", "population"}
    rows = data["paper"]["rows"]
    assert rows[0]["environment"] == "average" and rows[0]["runs"] == 2 * 2  # two folders of two runs each
    mean = np.mean([t.rate.success_rate for t in typed.readings["paper"].trials])
    assert rows[0]["success_rate"] == pytest.approx(mean)
    assert {r["family"] for r in rows} == {"tests", "start_positions", "obstacles", "moving_source"}
    assert all(r["short_of_paper"] == (r["success_rate"] < r["paper_success_rate"]) for r in rows)
    assert "Table 6: start poses, TL" in (tmp_path / "h.md").read_text()


def test_genomes_reload(smoke):
    _, out, summary = smoke
    best = summary.evolution.global_front[0]
    genome = load_genome(out / "genomes.npz", best.run, best.member)
    assert int(genome.hidden_mask.sum()) == best.hidden
    with zipfile.ZipFile(out / "genomes.npz") as kept:  # a file that is kept is deflated
        assert {entry.compress_type for entry in kept.infolist()} == {zipfile.ZIP_DEFLATED}


def test_resume_gives_the_uninterrupted_result(smoke, tmp_path, capsys):
    cfg, _, summary = smoke
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(KeyboardInterrupt):
        run_experiment(cfg, tmp_path, stop_after=2, progress=False)
    assert "holds files this toolkit did not write (notes.txt); they stay" in capsys.readouterr().err
    assert not (tmp_path / "summary.json").exists()
    with pytest.raises(ConfigError, match=r"continue it with resume=True, or replace it with overwrite=True") as error:
        run_experiment(cfg, tmp_path, progress=False)
    assert "--" not in str(error.value)  # the API's words, not the command line's
    first = checkpoint.load_sittings(tmp_path / CHECKPOINT)
    resumed = run_experiment(cfg, tmp_path, resume=True, progress=False)
    assert without_timing(resumed) == without_timing(summary)
    # The timing adds up both sittings: the first compiled, the second (this process's cache) hardly did.
    assert (first.sittings, resumed.timing.sittings, summary.timing.sittings) == (1, 2, 1)
    assert first.compile_s > 0 and resumed.timing.compile_s > first.compile_s
    assert resumed.timing.evolution_s >= first.evolution_s > 0
    assert resumed.timing.total_s > first.compile_s + first.evolution_s + resumed.timing.tests_s
    assert "over 2 sittings" in (tmp_path / "report.md").read_text()
    assert read_summary(tmp_path / "summary.json").timing == resumed.timing  # summary.json keeps the sittings
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_the_moving_source_table_says_when_a_spot_is_at_the_robots_start(smoke):
    _, out, _ = smoke  # smoke.yaml: the robot starts at CO, and the source moves to CO
    assert "spot CO lies within the success radius (0.3 m) of the robot's start (CO)" in (out / "report.md").read_text()


def test_resuming_a_finished_run_rewrites_nothing(smoke):
    from mjx_khepera._src.cli.run import main as run_main

    cfg, out, summary = smoke
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir() if not p.name.startswith(".")}
    assert run_experiment(cfg, out, resume=True, progress=False) == summary
    code, err = run_capturing(run_main, ["--config", str(SMOKE), "--out", str(out), "--no-cache", "--resume"])
    assert code == 0 and "already finished: nothing to resume" in err, err
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir() if not p.name.startswith(".")} == before
    with pytest.raises(ConfigError, match="replace them with overwrite=True, or choose another folder"):
        run_experiment(cfg, out, progress=False)


def test_bad_config_fails_before_compiling(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("optimiser:\n  generatoins: 3\n")
    result = subprocess.run(
        [sys.executable, "-m", "mjx_khepera.run", "--config", str(bad), "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 2 and "generatoins" in result.stderr and "Traceback" not in result.stderr
    missing = subprocess.run(
        [sys.executable, "-m", "mjx_khepera.run", "--config", "nope.yaml", "--out", "x"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert missing.returncode == 2 and "not found" in missing.stderr
    with pytest.raises(ConfigError, match="optimiser.population"):
        load_experiment(SMOKE, ["optimiser.population=2"])


def test_compare_table_reads_the_summary(smoke, tmp_path):
    from mjx_khepera._src.cli.compare import main

    _, out, summary = smoke
    assert main([str(out), "--out", str(tmp_path / "cmp.md")]) == 0
    table = json.loads((tmp_path / "cmp.json").read_text())["rows"]
    assert table[0]["algorithm"] == "pde" and table[0]["evaluations"] == 4 * 12 * 2
    assert table[0]["success_rate"]["n"] == 2
    volumes = table[0]["hypervolume_at"]  # after 1, 2 and 4 of the 4 generations, mean over the 2 repeats
    with open(out / "generations.csv", newline="") as f:
        last = [float(r["hypervolume"]) for r in csv.DictReader(f) if r["generation"] == "4"]
    assert list(volumes) == ["1", "2", "4"] and volumes["4"] == pytest.approx(sum(last) / 2)
    assert "PDE-EMO" in (tmp_path / "cmp.md").read_text()


def test_compare_counts_the_evaluations_the_log_records(smoke, tmp_path):
    """PDE's acceptance scores children besides the members: the table's evaluations are the log's, not the
    config's members x generations."""
    from mjx_khepera._src.reporting.comparison import evaluations_spent, generation_log

    _, out, _ = smoke
    with open(out / "generations.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert evaluations_spent(generation_log(out), 1) == 4 * 12 * 2  # every child placed: the members alone
    for r in rows:
        r["evaluations"] = "30"  # as a generation of 12 members and 18 children scored
    with open(tmp_path / "generations.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    assert evaluations_spent(generation_log(tmp_path), 5) == len(rows) * 30 * 5
    assert evaluations_spent(generation_log(tmp_path / "nowhere"), 5) is None


def test_compare_without_out_prints_the_table_and_writes_nothing(smoke, tmp_path, capsys, monkeypatch):
    from mjx_khepera._src.cli.compare import main

    _, out, _ = smoke
    monkeypatch.chdir(tmp_path)
    assert main([str(out)]) == 0
    assert "PDE-EMO" in capsys.readouterr().out and not any(tmp_path.iterdir())


def test_ablation_table_reads_the_summary(smoke, tmp_path):
    from mjx_khepera._src.cli.ablation import main

    _, out, summary = smoke
    assert main([str(out), "--out", str(tmp_path / "abl.md")]) == 0
    saved = json.loads((tmp_path / "abl.json").read_text())
    (base,) = saved["rows"]["rf_localization"]  # a single run: its own base, nothing to decide
    assert base["choice"] == {} and base["repeats"] == 2 and saved["decisions"] == saved["adopted"] == []
    rates = [t.rate.success_rate for t in summary.readings["paper"].trials]
    assert base["success_rate"]["mean"] == pytest.approx(np.mean(rates))


@pytest.mark.slow
def test_kill_9_then_resume_gives_the_uninterrupted_result(smoke, tmp_path):
    """A run killed outright (SIGKILL, after its first checkpoint) resumes to the uninterrupted run's result."""
    import os
    import signal
    import time

    cfg, _, summary = smoke
    out = tmp_path / "killed"
    process = subprocess.Popen(
        [sys.executable, "-m", "mjx_khepera.run", "--config", str(SMOKE), "--out", str(out), "--quiet"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 600
    while not (out / "checkpoint.npz").exists() and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    assert (out / "checkpoint.npz").exists() and not (out / "summary.json").exists()
    resumed = run_experiment(cfg, out, resume=True, progress=False)
    assert without_timing(resumed) == without_timing(summary)
    assert not [p for p in out.iterdir() if TEMPORARY.match(p.name)], "no temporary file is left behind"


def test_validity_is_reported(smoke):
    _, out, summary = smoke
    assert summary.validity.valid and summary.validity.reasons == ()
    assert summary.validity.penetration_bound_m == pytest.approx(5.632e-3)
    assert summary.checks.max_penetration_m < 2e-3 and summary.checks.test_episodes > 0
    assert "INVALID" not in (out / "report.md").read_text()


def test_a_run_that_tested_too_little_or_diverged_is_invalid(smoke):
    from mjx_khepera._src.reporting.validity import validity

    cfg, _, summary = smoke
    strict = dataclasses.replace(cfg.validity, min_test_episodes=10**6, max_penetration_steps=0.0)
    broken = dataclasses.replace(summary, diverged_in_evolution=10**6, config=dataclasses.replace(cfg, validity=strict))
    verdict = validity(broken)
    assert not verdict.valid
    text = " ".join(verdict.reasons)
    assert "validity.min_test_episodes" in text and "validity.max_diverged_fraction" in text


def signal_after_generation_1(monkeypatch, signum):
    """The signal sent from inside the loop once generation 1 is shown, so the moment is exact; returns the
    progress line's own method."""
    import signal

    from mjx_khepera._src.experiment.progress import Progress

    shown = Progress.generation

    def generation_then_signal(self, done, rows, **kwargs):
        shown(self, done, rows, **kwargs)
        if done == 1:
            signal.raise_signal(signum)

    monkeypatch.setattr(Progress, "generation", generation_then_signal)
    return shown


def test_ctrl_c_finishes_the_generation_checkpoints_and_prints_the_command_that_resumes(smoke, tmp_path, monkeypatch):
    """SIGINT after generation 1 (sent from inside the loop, so the moment is exact): exit 130, one line with the
    resume command, no traceback; that command finishes the run as if it had never stopped."""
    import shlex
    import signal

    from mjx_khepera._src.cli.run import main as run_main
    from mjx_khepera._src.experiment.progress import Progress

    cfg, _, summary = smoke
    shown = signal_after_generation_1(monkeypatch, signal.SIGINT)
    out = tmp_path / "run"
    argv = ["--config", str(SMOKE), "--out", str(out), "--no-cache"]
    code, err = run_capturing(run_main, argv)
    command = f"mjx-khepera run {shlex.join(argv)} --resume"
    assert code == 130 and "Traceback" not in err, err
    assert err.splitlines()[-1] == f"interrupted after generation 1 of 4 (checkpoint written): continue with: {command}"
    assert (out / "checkpoint.npz").is_file() and not (out / "summary.json").exists()
    monkeypatch.setattr(Progress, "generation", shown)
    code, err = run_capturing(run_main, shlex.split(command)[2:])
    assert code == 0 and "evolving (generations 2-4 of 4" in err, err
    assert without_timing(read_summary(out / "summary.json")) == without_timing(summary)


def run_capturing(main, argv: list[str]) -> tuple[int, str]:
    import contextlib
    import io

    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = main(argv)
    return code, err.getvalue()


def test_an_interrupted_overwrite_puts_the_old_results_back(smoke, tmp_path):
    import shutil

    from mjx_khepera._src.experiment.interrupt import Interrupted

    cfg, out, _ = smoke
    copy = tmp_path / "run"
    shutil.copytree(out, copy)
    before = {p.name: p.read_bytes() for p in copy.iterdir() if p.is_file()}
    with pytest.raises(Interrupted):
        run_experiment(cfg, copy, overwrite=True, stop_after=1, progress=False)
    assert {p.name: p.read_bytes() for p in copy.iterdir() if p.is_file()} == before


# Several generations per device call (optimiser.generations_per_call) give the results of one per call, bit for
# bit: the log, the genomes and the summary, also when the last call is shorter than the others and when the run
# is interrupted and resumed in between, each against the smoke run (one per call).


def results(out) -> dict:
    """What a run leaves that must not depend on the calls: log bytes, genome arrays, summary (timing and the
    setting itself apart: it is saved in the config)."""
    summary = json.loads((out / "summary.json").read_text())
    summary.pop("timing")
    del summary["config"]["optimiser"]["generations_per_call"]
    with np.load(out / "genomes.npz") as f:
        genomes = {k: f[k] for k in f.files}
    return {"csv": (out / "generations.csv").read_bytes(), "genomes": genomes, "summary": summary}


def assert_same(a: dict, b: dict) -> None:
    assert a["csv"] == b["csv"]
    assert a["genomes"].keys() == b["genomes"].keys()
    for k, x in a["genomes"].items():
        y = b["genomes"][k]
        assert x.dtype == y.dtype and np.array_equal(x, y, equal_nan=True), k
    assert a["summary"] == b["summary"]


@pytest.fixture(scope="module")
def one_per_call(smoke):
    return results(smoke[1])  # the smoke run is one generation per call


def test_five_per_call_with_a_shorter_last_call_is_the_same_run(one_per_call, tmp_path):
    cfg = load_experiment(SMOKE, ["optimiser.generations_per_call=5"])  # 4 generations: one call, one skipped
    assert cfg.optimiser.generations == 4
    run_experiment(cfg, tmp_path, progress=False)
    assert_same(results(tmp_path), one_per_call)


@pytest.mark.slow
def test_three_per_call_interrupted_and_resumed_is_the_same_run(one_per_call, tmp_path):
    cfg = load_experiment(SMOKE, ["optimiser.generations_per_call=3"])
    with pytest.raises(KeyboardInterrupt):
        run_experiment(cfg, tmp_path, stop_after=2, progress=False)  # a call of 2, the checkpoint at 2
    rows = (tmp_path / "generations.csv").read_text().splitlines()
    assert [r.split(",")[0] for r in rows[1:]] == ["1", "1", "2", "2"]  # two repeats a generation
    run_experiment(cfg, tmp_path, resume=True, progress=False)  # a call of 2 of 3, the last one skipped
    assert_same(results(tmp_path), one_per_call)


@pytest.mark.parametrize("signame", ["SIGTERM", "SIGHUP"])
def test_a_signal_to_end_mid_evolution_acts_as_ctrl_c(signame, smoke, tmp_path, monkeypatch):
    """SIGTERM (or a closed terminal's SIGHUP) after generation 1: the generation in hand finishes, a checkpoint at
    the stop, one line with the command that resumes, exit 128 + the signal, the folder's lock released."""
    import shlex
    import signal

    from mjx_khepera._src.cli.run import main as run_main

    signum = getattr(signal, signame)
    signal_after_generation_1(monkeypatch, signum)
    out = tmp_path / "run"
    argv = ["--config", str(SMOKE), "--out", str(out), "--no-cache"]
    code, err = run_capturing(run_main, argv)
    command = f"mjx-khepera run {shlex.join(argv)} --resume"
    assert code == 128 + signum and "Traceback" not in err, err
    assert f"{signame}: finishing this generation, then writing a checkpoint" in err
    assert (
        err.splitlines()[-1]
        == f"stopped by {signame} after generation 1 of 4 (checkpoint written): continue with: {command}"
    )
    with np.load(out / "checkpoint.npz") as f:
        assert f["generation"].max() == 1  # the stop's own checkpoint (checkpoint_every is 2)
    assert not (out / ".mjx_khepera.lock").exists() and not (out / "summary.json").exists()
    assert signal.getsignal(signum) is signal.SIG_DFL, "the command gives the process its handlers back"


@pytest.mark.parametrize("signame, code", [("SIGINT", 130), ("SIGTERM", 143)])
def test_a_signal_after_the_run_has_finished_says_so(signame, code):
    """Once the run is done (the atexit hooks of JAX still to come), a signal says that its results are complete."""
    script = (
        "import signal\n"
        "from mjx_khepera._src.cli import run\n"
        "run._when_finished('runs/x')\n"
        f"signal.raise_signal(signal.{signame})\n"
        "print('not reached')\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    name = "Ctrl-C" if signame == "SIGINT" else signame
    assert done.returncode == code and done.stdout == "", done.stderr
    assert done.stderr.strip() == f"{name}: the run had finished; runs/x holds its complete results"


def _swallowing(call):
    """`call` with a Ctrl-C inside it that something swallows (as a callback from compiled code can)."""
    import signal

    def wrapped(*args, **kwargs):
        try:
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt:
            pass
        return call(*args, **kwargs)

    return wrapped


def test_a_ctrl_c_swallowed_while_writing_still_stops_the_run_and_a_rerun_offers_resume(smoke, tmp_path, monkeypatch):
    from mjx_khepera._src.cli.run import main as run_main
    from mjx_khepera._src.reporting import report

    monkeypatch.setattr(report, "write_report", _swallowing(report.write_report))
    out = tmp_path / "run"
    argv = ["--config", str(SMOKE), "--out", str(out), "--no-cache", "--quiet"]
    code, err = run_capturing(run_main, argv)
    assert code == 130 and "Traceback" not in err and (out / "report.md").is_file(), err
    assert err.splitlines()[-1].startswith("interrupted after generation 4 of 4 (checkpoint written): continue with")
    assert not (out / "summary.json").exists(), "summary.json is written last: the folder holds no finished run"
    monkeypatch.undo()
    code, err = run_capturing(run_main, argv)
    assert code == 2 and "holds an interrupted run (checkpoint at generation 4)" in err and "--resume" in err


def _invalid_copy(out: Path, folder: Path, summary: dict, seeds: str = "selection") -> Path:
    """A copy of the smoke run whose recorded checks the validity rule rejects (a robot 6 mm into a wall)."""
    import shutil

    shutil.copytree(out, folder)
    broken = {**summary, "checks": {**summary["checks"], "max_penetration_m": 6.0e-3},
              "protocol": {**summary["protocol"], "seeds": seeds}}  # fmt: skip
    (folder / "summary.json").write_text(json.dumps(broken))
    return folder


@pytest.mark.parametrize("command", ["compare", "ablation", "heldout"])
def test_the_tables_leave_out_an_invalid_run_and_say_so(smoke, tmp_path, capsys, command):
    import importlib
    import shutil

    _, out, _ = smoke
    summary = raw(out)
    main = importlib.import_module(f"mjx_khepera._src.cli.{command}").main
    seeds = "held-out" if command == "heldout" else "selection"
    bad = _invalid_copy(out, tmp_path / "bad", summary, seeds)
    good = tmp_path / "good"
    shutil.copytree(out, good)
    (good / "summary.json").write_text(json.dumps({**summary, "protocol": {**summary["protocol"], "seeds": seeds}}))
    table = tmp_path / "t.md"
    assert main([str(good), str(bad), "--out", str(table)]) == 3
    err = capsys.readouterr().err
    assert f"note: {bad}: left out of the table, the run failed its validity checks (a robot went 6.00 mm" in err
    text, saved = table.read_text(encoding="utf-8"), json.loads(table.with_suffix(".json").read_text())
    assert f"Left out, having failed their validity checks: `{bad}` (a robot went 6.00 mm" in text
    assert list(saved["left_out"]) == [str(bad)]
    if command == "compare":
        assert [r["run"] for r in saved["rows"]] == [str(good)]
    table.unlink()
    assert main([str(bad), "--out", str(table)]) == 3
    line = [x for x in capsys.readouterr().err.splitlines() if x.startswith("error:")]
    assert line == [f"error: every run given failed its validity checks, so nothing was written ({bad}: a robot went "
                    f"6.00 mm into a wall or obstacle (5.63 mm allowed: validity.max_penetration_steps 2 steps' "
                    "advance))"] and not table.exists()  # fmt: skip


@pytest.fixture
def ascii_locale():
    """The process's locale as LANG=C sets it (ASCII): a file written without naming its encoding fails."""
    import locale

    locale.setlocale(locale.LC_CTYPE, "C")
    try:
        yield
    finally:
        locale.setlocale(locale.LC_CTYPE, "")


def test_every_file_is_written_as_utf8_under_an_ascii_locale(smoke, tmp_path, ascii_locale):
    import shutil

    from mjx_khepera._src.cli.compare import main as compare_main
    from mjx_khepera._src.cli.run import main as run_main

    _, out, _ = smoke
    copy = tmp_path / "run"
    shutil.copytree(out, copy)
    for name in ("report.md", "summary.json"):  # as a run stopped while writing leaves it
        (copy / name).unlink()
    code, err = run_capturing(run_main, ["--config", str(SMOKE), "--out", str(copy), "--no-cache", "--resume"])
    assert code == 0 and (copy / "summary.json").is_file(), err  # the tests again, every file written again
    assert "—" in (copy / "report.md").read_text(encoding="utf-8")
    assert compare_main([str(copy), "--out", str(tmp_path / "c.md")]) == 0
    assert "±" in (tmp_path / "c.md").read_text(encoding="utf-8")


def test_compare_prints_its_table_under_lang_c(smoke, tmp_path):
    import os

    _, out, _ = smoke
    env = {**os.environ, "LANG": "C", "LC_ALL": "C", "PYTHONUTF8": "0"}
    done = subprocess.run(
        [sys.executable, "-m", "mjx_khepera", "compare", str(out), "--out", str(tmp_path / "c.md")],
        capture_output=True,
        env=env,
        timeout=120,
    )
    assert done.returncode == 0 and b"Traceback" not in done.stderr, done.stderr[-2000:]
    assert b"\\xb1" in done.stdout and "±" in (tmp_path / "c.md").read_text(encoding="utf-8")


@pytest.mark.slow
def test_a_whole_run_under_lang_c(tmp_path):
    import os

    env = {**os.environ, "LANG": "C", "LC_ALL": "C", "PYTHONUTF8": "0"}
    argv = ["--config", str(SMOKE), "--out", str(tmp_path / "run"), "--quiet", "--set", "optimiser.generations=2"]
    done = subprocess.run([sys.executable, "-m", "mjx_khepera.run", *argv], capture_output=True, env=env, timeout=900)
    assert done.returncode == 0 and b"Traceback" not in done.stderr, done.stderr[-2000:]
    assert "—" in (tmp_path / "run" / "report.md").read_text(encoding="utf-8")


@pytest.mark.slow
def test_a_library_caller_that_stops_a_run_and_exits_exits_cleanly(tmp_path):
    """run_experiment(stop_after=1), the interrupt caught, then the interpreter exits while the tests' programs
    may still compile in their thread: exit code 0, no abort."""
    script = (
        "import sys\n"
        "from mjx_khepera._src.experiment import load_experiment\n"
        "from mjx_khepera._src.experiment.interrupt import Interrupted\n"
        "from mjx_khepera._src.experiment.pipeline import run_experiment\n"
        f"cfg = load_experiment({str(SMOKE)!r}, ['optimiser.generations=2'])\n"
        "try:\n"
        f"    run_experiment(cfg, {str(tmp_path / 'run')!r}, stop_after=1, progress=False)\n"
        "except Interrupted as stop:\n"
        "    print('stopped', stop.generation)\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=900)
    assert done.returncode == 0 and done.stdout.strip().endswith("stopped 1"), done.stderr[-2000:]


def test_a_stop_swallowed_inside_a_callback_leaves_one_line_and_no_traceback(capfd):
    """A signal's exception raised where Python cannot pass it on (XLA's garbage-collector callback, for one) is
    "ignored" with a traceback by default; within a run it is one line, and other such exceptions are untouched."""
    import gc

    from mjx_khepera._src.experiment.interrupt import Terminated, stoppable

    class StopsWhenCollected:
        def __init__(self, error):
            self.error, self.cycle = error, self

        def __del__(self):
            raise self.error

    passed_on, before = [], sys.unraisablehook
    sys.unraisablehook = lambda unraisable: passed_on.append(unraisable.exc_value)
    try:
        with stoppable():
            StopsWhenCollected(Terminated())
            gc.collect()
            err = capfd.readouterr().err
            assert "stopping at the next safe point" in err and "Traceback" not in err and not passed_on
            StopsWhenCollected(ValueError("other"))
            gc.collect()
        assert [str(e) for e in passed_on] == ["other"]  # the hook in place before has it
    finally:
        sys.unraisablehook = before
