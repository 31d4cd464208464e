"""Several generations per device call (optimiser.generations_per_call) give the results of one per call, bit for
bit: the log, the genomes and the summary, also when the last call is shorter than the others and when the run
is interrupted and resumed in between."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from mjx_khepera.experiment import load_experiment
from mjx_khepera.experiment.pipeline import run_experiment

SMOKE = Path(__file__).parents[2] / "configs" / "smoke.yaml"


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
def one_per_call(tmp_path_factory):
    out = tmp_path_factory.mktemp("k1")
    run_experiment(load_experiment(SMOKE), out, progress=False)
    return results(out)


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
