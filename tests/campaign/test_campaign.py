"""Campaigns: the committed ones fit one lent machine's call by their estimate; a bad file is one line; a smoke
campaign stopped twice (SIGTERM, then kill -9 of the campaign's process) resumes to the bytes of one that was not."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from mjx_khepera._src import provenance
from mjx_khepera._src.campaign import estimate, execute, plan
from mjx_khepera._src.cli.campaign import main
from mjx_khepera._src.config import ConfigError

ROOT = Path(__file__).parents[2]
ONE_CALL_S = 9 * 60  # a lent machine's call is 10 minutes; a campaign must fit one with a minute to spare
TINY = [  # two generations more than a checkpoint apart, robustness tests off: the smallest resumable run
    "optimiser.generations=5",
    "output.checkpoint_every=1",
    "optimiser.population=8",
    "evaluation.robustness=[]",
    "env.sim.episode_s=3.2",
]


@pytest.mark.parametrize("path", sorted((ROOT / "campaigns").glob("*.yaml")), ids=lambda p: p.stem)
def test_each_committed_campaign_fits_one_call_on_one_h100(path):
    campaign = plan.load_campaign(path)
    seconds = estimate.campaign_seconds(campaign, estimate.H100)
    assert sum(seconds) <= ONE_CALL_S, dict(zip((s.name for s in campaign.steps), seconds))


@pytest.mark.parametrize(
    "text, words",
    [
        ("steps: []", "must hold 'steps:'"),
        ("steps: [{name: a}]", "exactly one of run"),
        ("steps: [{name: a, run: x.yaml, bench: [300]}]", "exactly one of run"),
        ("steps: [{name: a, run: x.yaml}, {name: a, run: y.yaml}]", "used by an earlier step"),
        ("steps: [{name: a, run: x.yaml, cache: b}]", "'campaign', 'cold' or an earlier step's name"),
        ("steps: [{name: a, run: x.yaml, out: ../b}]", "a relative path inside the campaign's folder"),
        ("steps: [{name: a, bench: [0]}]", "integers in [1, 1000000]"),
        ("steps: [{name: a, bench: [100000000000000000000]}]", "integers in [1, 1000000]"),
        ("steps: [{name: a, heldout: [a]}]", "reads itself"),
        ("steps: [{name: a, heldout: [b]}, {name: b, run: x.yaml}]", "reads 'b', a later step"),
        ("steps: [{name: a, heldout: [nowhere/b]}]", "neither an earlier step nor a folder that exists"),
        ("steps: [{name: a, run: x.yaml, out: campaign.md}]", "the campaign's own"),
        ("steps: [{name: a, run: x.yaml, out: logs/a}]", "the campaign's own"),
        ("steps: [{name: a, run: x.yaml, args: [--out, /elsewhere, --overwrite]}]", "--out is the campaign's"),
        ("steps: [{name: a, run: x.yaml, args: [--out=/elsewhere]}]", "is the campaign's to set"),
        ("steps: [{name: a, run: x.yaml, colour: red}]", "unknown key 'colour'"),
        ("steps: [{name: a, heldout: [b], set: [seed=1]}]", "only run, paper and landscape steps"),
        ("steps: [{name: 'a b', run: x.yaml}]", "one plain name"),
    ],
)
def test_a_bad_campaign_file_is_one_line_naming_the_step(tmp_path, text, words):
    path = tmp_path / "c.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=None) as caught:
        plan.load_campaign(path)
    assert words in str(caught.value) and "\n" not in str(caught.value)


def test_the_dry_run_prints_each_step_with_both_estimates(capsys):
    assert main([str(ROOT / "campaigns" / "heldout.yaml"), "--dry-run", "--out", "/nonexistent/out"]) == 0
    out = capsys.readouterr().out
    assert "phototaxis_heldout" in out and "H100" in out and "here" in out and "left: 5 steps" in out
    assert not Path("/nonexistent/out").exists()


def _one_step(folder: Path, args: str = "") -> Path:
    path = folder / "one.yaml"
    path.write_text(f"steps:\n  - {{name: a, run: configs/smoke.yaml{args}}}\n")
    return path


@pytest.mark.parametrize(
    "flags, words",
    [
        (["--archive", "HOLDS"], "an archive never replaces a file"),
        (["--archive", "run.txt"], "name a .tgz file"),
        (["--archive", "FOLDER"], "name a .tgz file"),
        (["--archive", "RUN/summary.tgz"], None),  # allowed: a new .tgz, no command owns that name
        (["--out", "RUN"], "is the folder of `python -m mjx_khepera.run`; a campaign needs a folder of its own"),
    ],
)
def test_an_archive_or_a_folder_that_is_not_the_campaigns_is_refused_before_anything_runs(
    tmp_path, capsys, flags, words
):
    run = tmp_path / "run"
    run.mkdir()
    (run / ".mjx_khepera.json").write_text(json.dumps({"made_by": "python -m mjx_khepera.run", "files": []}))
    (tmp_path / "holds.tgz").write_bytes(b"someone's file")
    names = {"HOLDS": tmp_path / "holds.tgz", "FOLDER": tmp_path, "RUN": run, "run.txt": tmp_path / "run.txt"}
    flags = [str(names[f]) if f in names else f.replace("RUN", str(run)) for f in flags]
    code = main([str(_one_step(tmp_path)), "--dry-run", *flags, *([] if "--out" in flags else ["--out", "/x/o"])])
    err = capsys.readouterr().err
    assert (code, words is None or words in err) == (0 if words is None else 2, True), err
    assert (tmp_path / "holds.tgz").read_bytes() == b"someone's file" and not (tmp_path / "run.txt").exists()


def test_a_step_flag_its_command_does_not_take_fails_the_dry_run(tmp_path, capsys):
    assert main([str(_one_step(tmp_path, ", args: [--frobnicate]")), "--dry-run", "--out", "/x/o"]) == 2
    assert "steps[0] (a).args: mjx-khepera run: error: unrecognized arguments: --frobnicate" in capsys.readouterr().err


def test_a_folder_given_as_the_campaign_file_is_named_as_one(tmp_path, capsys):
    assert main([str(tmp_path), "--dry-run"]) == 2
    assert "is a folder; name a campaign YAML file" in capsys.readouterr().err


def test_an_unknown_only_step_is_exit_code_2(capsys):
    assert main([str(ROOT / "campaigns" / "heldout.yaml"), "--only", "nope", "--dry-run"]) == 2
    assert "--only nope: no such step" in capsys.readouterr().err


def _smoke_campaign(folder: Path) -> Path:
    sets = ", ".join(json.dumps(s) for s in TINY)
    text = f"""steps:
  - {{name: a, run: configs/smoke.yaml, set: [{sets}, seed=0]}}
  - {{name: b, run: configs/smoke.yaml, set: [{sets}, seed=7]}}
  - {{name: table, compare: [a, b]}}
"""
    path = folder / "smoke.yaml"
    path.write_text(text)
    return path


def _argv(path: Path, out: Path) -> list[str]:
    return [sys.executable, "-m", "mjx_khepera", "campaign", str(path), "--out", str(out), "--quiet"]


def _start(path: Path, out: Path) -> subprocess.Popen:
    return subprocess.Popen(_argv(path, out), cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _when(condition, proc: subprocess.Popen, timeout: float = 300.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert proc.poll() is None, f"finished before the interrupt: {proc.stdout.read()[-2000:]}"
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.05)


def _same_results(a: Path, b: Path) -> None:
    for step in ("a", "b"):
        for name in ("generations.csv", "controllers.csv"):
            assert (a / step / name).read_bytes() == (b / step / name).read_bytes(), (step, name)
        with np.load(a / step / "genomes.npz") as x, np.load(b / step / "genomes.npz") as y:
            assert sorted(x) == sorted(y) and all(np.array_equal(x[k], y[k]) for k in x), step
        summaries = [json.loads((f / step / "summary.json").read_text()) for f in (a, b)]
        for s in summaries:
            s.pop("timing"), s.pop("provenance")
        assert summaries[0] == summaries[1], step
    tables = [json.loads((f / "table.json").read_text()) for f in (a, b)]
    strip = lambda rows: [{k: v for k, v in r.items() if k not in ("wall_s", "evolution_s", "run")} for r in rows]  # noqa: E731
    assert strip(tables[0]["rows"]) == strip(tables[1]["rows"])


def test_a_smoke_campaign_stopped_twice_resumes_to_the_same_bytes(tmp_path):
    path = _smoke_campaign(tmp_path)
    whole, stopped = tmp_path / "whole", tmp_path / "stopped"
    done = subprocess.run(_argv(path, whole), cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]

    first = _start(path, stopped)  # 1: SIGTERM once step a has checkpointed
    _when(lambda: (stopped / "a" / "checkpoint.npz").is_file(), first)
    first.send_signal(signal.SIGTERM)
    assert first.wait(120) == 130, first.stdout.read()[-2000:]
    state = json.loads((stopped / execute.STATE).read_text())
    assert state["steps"]["a"]["status"] == "interrupted" and state["steps"]["table"]["status"] == "pending"

    second = _start(path, stopped)  # 2: kill -9 once step b has started; its run is told and checkpoints
    _when(lambda: (stopped / "b" / "checkpoint.npz").is_file(), second)
    pid = json.loads((stopped / execute.STATE).read_text())["steps"]["b"].get("pid")
    os.kill(second.pid, signal.SIGKILL)
    second.wait(30)

    third = subprocess.run(_argv(path, stopped), cwd=ROOT, capture_output=True, text=True)
    assert third.returncode == 0, third.stdout[-2000:] + third.stderr[-2000:]
    state = json.loads((stopped / execute.STATE).read_text())
    assert [state["steps"][s]["status"] for s in ("a", "b", "table")] == ["done"] * 3
    assert len(state["steps"]["a"]["attempts"]) == 2 and len(state["calls"]) == 3
    assert pid is None or not execute.process_alive(pid)
    _same_results(whole, stopped)
    assert "| a | run | done |" in (stopped / execute.SUMMARY).read_text()
    code = provenance.model_code()  # each call and attempt names the code that ran it
    attempts = state["steps"]["a"]["attempts"]
    assert {c["model_code"] for c in state["calls"]} == {a["model_code"] for a in attempts} == {code}
    assert f"| {code} | `a` |" in (stopped / execute.SUMMARY).read_text()

    again = subprocess.run(_argv(path, stopped), cwd=ROOT, capture_output=True, text=True)
    assert again.returncode == 0 and again.stdout.count("already: skipped") == 3


def test_the_archive_leaves_out_plots_caches_and_locks(tmp_path):
    out = tmp_path / "c"
    (out / "run" / ".previous-12").mkdir(parents=True)
    (out / execute.CACHES / "x").mkdir(parents=True)
    for name in ("run/summary.json", "run/fronts.png", "run/.mjx_khepera.lock", "run/.previous-12/old.json",
                 f"{execute.CACHES}/x/blob", "campaign.json"):  # fmt: skip
        (out / name).write_text("{}")
    archive = tmp_path / "c.tgz"
    execute.archive(out, archive)
    import tarfile

    with tarfile.open(archive) as tar:
        names = sorted(tar.getnames())
    assert names == ["c", "c/campaign.json", "c/run", "c/run/summary.json"]


def test_a_levers_step_writes_its_json_and_replaces_it_only_when_run_again(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("steps: [{name: speed, levers: configs/phototaxis.yaml, args: [--budget-s, '100']}]")
    step = plan.load_campaign(path).steps[0]
    target = tmp_path / step.out
    assert step.out == "speed.json"
    argv = execute.command(step, tmp_path, target)
    assert argv[3:] == ["levers", "--config", "configs/phototaxis.yaml", "--out", str(target), "--budget-s", "100"]
    target.write_text("{}")
    assert "--overwrite" in execute.command(step, tmp_path, target)
    assert estimate.step_seconds(step, estimate.H100, cold=True) == 160.0


def test_every_committed_campaign_state_reads_and_writes_back_the_same(tmp_path):
    """campaign.json has one reader and one writer (campaign.state): the study's committed states go through both
    unchanged, and a state of another shape is refused in one line."""
    from mjx_khepera._src.campaign.state import state_from_json, state_json

    committed = sorted((ROOT / "results" / "ablation" / "campaigns").glob("*.json"))
    assert committed
    for path in committed:
        data = json.loads(path.read_text(encoding="utf-8"))
        state = state_from_json(data)
        assert state is not None and state.steps and all(r.attempts for r in state.steps.values()), path
        assert json.dumps(state_json(state)) == json.dumps(data), path
    assert state_from_json({"calls": [], "steps": {"a": {"status": "done"}}}) is None  # no attempts
    (tmp_path / execute.STATE).write_text(json.dumps({"calls": [], "steps": {"a": {"status": "finished?"}}}))
    with pytest.raises(ConfigError, match="not a campaign's readable state"):
        execute.read_state(tmp_path, plan.load_campaign(ROOT / "campaigns" / "levers.yaml"))
