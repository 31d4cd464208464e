"""Every file a command reads back is untrusted input: the same corruptions (empty, cut short, random bytes, JSON
of the wrong shape, JSON nested past Python's parser, an archive whose header declares terabytes) fed to each
reader of a finished run's files give one line naming the file and exit code 2 (ConfigError from the API), never a
traceback, and change nothing on disk."""

from __future__ import annotations

import io
import json
import random
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

import mjx_khepera
from mjx_khepera._src.cli.campaign import main as campaign_main
from mjx_khepera._src.cli.compare import main as compare_main
from mjx_khepera._src.cli.replay import main as replay_main
from mjx_khepera._src.config import ConfigError

ROOT = Path(__file__).parents[2]


def declares_terabytes(data: bytes) -> bytes:
    """A small .npz whose one array's header claims 10^12 float32 values: a reader that trusts it allocates 4 TB."""
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": "<f4", "fortran_order": False, "shape": (10**12,)})
    archive = io.BytesIO()
    with zipfile.ZipFile(archive, "w") as z:
        z.writestr("objectives.npy", header.getvalue())
    return archive.getvalue()


RUN = ROOT / "results" / "phototaxis"  # a finished run's folder: summary.json, config.json, genomes.npz, marker
CORRUPTIONS = {
    "empty": lambda data: b"",
    "cut short": lambda data: data[: len(data) // 2],
    "random bytes": lambda data: random.Random(0).randbytes(4096),
    "a JSON list": lambda data: b"[1, 2]",
    "nested too deeply": lambda data: b"[" * 100_000 + b"]" * 100_000,
    "declares terabytes": declares_terabytes,
}
# campaign.json's shape, broken inside: a step's record that is not one
BAD_STATES = [*CORRUPTIONS, "a record that is a number"]
READERS = {  # the file, and the commands that read it: argv from the run's folder and a scratch folder
    "summary.json": {
        "compare": lambda run, tmp: compare_main([str(run)]),
        "replay": lambda run, tmp: replay_main([str(run), "--out", str(tmp / "replay"), "--quiet", "--no-cache"]),
    },
    "config.json": {
        "replay": lambda run, tmp: replay_main([str(run), "--out", str(tmp / "replay"), "--quiet", "--no-cache"]),
    },
    "genomes.npz": {
        "replay": lambda run, tmp: replay_main([str(run), "--out", str(tmp / "replay"), "--quiet", "--no-cache"]),
    },
    ".mjx_khepera.json": {
        "compare": lambda run, tmp: compare_main([str(run)]),
        "replay": lambda run, tmp: replay_main([str(run), "--out", str(tmp / "replay"), "--quiet", "--no-cache"]),
    },
}
CASES = [(f, c, r) for f, readers in READERS.items() for c in CORRUPTIONS for r in readers]


def corrupted_copy(tmp_path: Path, name: str, corruption: str) -> Path:
    run = tmp_path / "run"
    shutil.copytree(RUN, run, ignore=shutil.ignore_patterns("*.png"))
    (run / name).write_bytes(CORRUPTIONS[corruption]((RUN / name).read_bytes()))
    return run


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.mark.parametrize("name, corruption, reader", CASES, ids=[f"{f} {c} {r}" for f, c, r in CASES])
def test_a_corrupt_file_is_one_line_for_each_reader(tmp_path, capsys, name, corruption, reader):
    run = corrupted_copy(tmp_path, name, corruption)
    before = snapshot(run)
    assert READERS[name][reader](run, tmp_path) == 2
    err = capsys.readouterr().err
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and name in errors[0] and "Traceback" not in err, err[-800:]
    assert snapshot(run) == before  # nothing moved, removed or rewritten
    assert not (tmp_path / "replay" / "replay.json").exists()


@pytest.mark.parametrize("corruption", CORRUPTIONS)
def test_the_api_reads_a_corrupt_summary_as_one_config_error(tmp_path, corruption):
    run = corrupted_copy(tmp_path, "summary.json", corruption)
    with pytest.raises(ConfigError, match="summary.json: ") as caught:
        mjx_khepera.read_summary(run)
    assert "\n" not in str(caught.value)


@pytest.mark.parametrize("corruption", BAD_STATES)
def test_a_campaigns_corrupt_state_is_one_line(tmp_path, capsys, corruption):
    path = tmp_path / "c.yaml"
    path.write_text(f"steps: [{{name: a, compare: [{RUN}]}}]")
    out = tmp_path / "out"
    out.mkdir()
    state = b'{"campaign": "c.yaml", "calls": [], "steps": {"a": 5}}'
    good = b'{"campaign": "c.yaml", "calls": [], "steps": {}}'
    (out / "campaign.json").write_bytes(state if corruption not in CORRUPTIONS else CORRUPTIONS[corruption](good))
    assert campaign_main([str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "campaign.json" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1, err


@pytest.mark.parametrize("corruption", CORRUPTIONS)
def test_a_corrupt_checkpoint_is_one_line_for_resume(tmp_path, capsys, corruption):
    from mjx_khepera._src.cli.run import main as run_main
    from mjx_khepera._src.config import to_dict
    from mjx_khepera._src.experiment import load_experiment, outdir
    from mjx_khepera._src.files import atomic, clean, write_json

    smoke = ROOT / "configs" / "smoke.yaml"
    out = tmp_path / "run"
    with outdir.hold(out, outdir.RUN, None):  # a run's folder, its config the smoke run's, its checkpoint corrupt
        write_json(out / "config.json", clean(to_dict(load_experiment(smoke))))
        bad = CORRUPTIONS[corruption](b"PK\x03\x04" + bytes(4000))
        atomic(out / "checkpoint.npz", lambda tmp: tmp.write_bytes(bad))
    before = snapshot(out)
    assert run_main(["--config", str(smoke), "--out", str(out), "--resume", "--no-cache"]) == 2
    err = capsys.readouterr().err
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and "checkpoint.npz" in errors[0] and "Traceback" not in err, err[-800:]
    assert snapshot(out) == before


@pytest.mark.parametrize(
    "edit, words",
    [
        (lambda c: c["env"]["controller"].update(num_hidden=10), "disagree on env.controller.num_hidden"),
        (lambda c: c["env"]["task"].update(behaviour="rf_localization"), "disagree on env.task.behaviour"),
    ],
)
def test_a_replay_of_an_edited_config_is_refused(tmp_path, capsys, edit, words):
    """A config.json edited since its run (another behaviour, another network) would replay other controllers
    than the run's, or fail deep in JAX: it disagrees with summary.json, which says so."""
    run = tmp_path / "run"
    shutil.copytree(RUN, run, ignore=shutil.ignore_patterns("*.png"))
    config = json.loads((run / "config.json").read_text())
    edit(config)
    (run / "config.json").write_text(json.dumps(config))
    assert replay_main([str(run), "--out", str(tmp_path / "replay"), "--quiet", "--no-cache"]) == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err and not (tmp_path / "replay").exists(), err  # nothing left
