"""A checkpoint knows the run it belongs to: `--resume` refuses one written by another config (population, seed,
behaviour) or another version of the code, in one line naming the first differing key, before anything is
compiled. The checkpoints are real (an initial evolution of each config, saved as a run saves it)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import jax
import numpy as np
import pytest

from mjx_khepera._src import provenance
from mjx_khepera._src.cli.run import main as run_main
from mjx_khepera._src.config import ConfigError, to_dict
from mjx_khepera._src.evolution import checkpoint
from mjx_khepera._src.evolution.generation import init_evolution
from mjx_khepera._src.evolution.settings import run_plan
from mjx_khepera._src.experiment import load_experiment, outdir
from mjx_khepera._src.files import clean, write_json, write_npz

SMOKE = str(Path(__file__).parents[2] / "configs" / "smoke.yaml")
BASE = ["optimiser.generations=2"]
COMPILES: list[str] = []
jax.monitoring.register_event_duration_secs_listener(
    lambda name, *args, **kwargs: COMPILES.append(name) if name.endswith("backend_compile_duration") else None
)


def interrupted_run(out: Path, foreign: list[str]) -> dict[str, bytes]:
    """A folder as an interrupted run of smoke.yaml (BASE) leaves it, but holding the checkpoint of the config with
    `foreign` overrides (copied in from another run's folder)."""
    cfg, other = load_experiment(SMOKE, BASE), load_experiment(SMOKE, BASE + foreign)
    with outdir.hold(out, outdir.RUN, None):
        write_json(out / "config.json", to_dict(cfg))
        checkpoint.save_checkpoint(out / outdir.CHECKPOINT, init_evolution(run_plan(other)), [], other)
    return {p.name: p.read_bytes() for p in out.iterdir()}


def resume(out: Path, capsys, extra: list[str] = ()) -> tuple[int, str, float]:
    before, start = len(COMPILES), time.perf_counter()
    argv = ["--config", SMOKE, "--out", str(out), "--resume", "--no-cache", "--quiet"]
    code = run_main(argv + [a for o in BASE for a in ("--set", o)] + list(extra))
    seconds, err = time.perf_counter() - start, capsys.readouterr().err
    assert len(COMPILES) == before, "refused before anything is compiled"
    lines = [line for line in err.splitlines() if line.startswith("error:")]
    assert len(lines) == 1 and "Traceback" not in err, err
    return code, lines[0], seconds


@pytest.mark.parametrize(
    "foreign, words",
    [
        (["optimiser.population=16"], "optimiser.population is 16 there, 12 in this config"),
        (["seed=7"], "seed is 7 there, 0 in this config"),
        (["env.task.behaviour=phototaxis"], 'env.task.behaviour is "phototaxis" there, "rf_localization"'),
    ],
    ids=["population", "seed", "behaviour"],
)
def test_resume_refuses_another_runs_checkpoint(foreign, words, tmp_path, capsys):
    out = tmp_path / "run"
    before = interrupted_run(out, foreign)
    code, line, seconds = resume(out, capsys)
    assert code == 2 and "is not this run's checkpoint" in line and words in line, line
    assert "run:" not in line, "no command is suggested: the checkpoint is someone's"
    assert seconds < 10 and {p.name: p.read_bytes() for p in out.iterdir()} == before


def _rewrite(path: Path, change) -> None:
    with np.load(path) as f:
        arrays = {k: f[k] for k in f.files}
    change(arrays)
    write_npz(path, arrays)


def _rewrite_record(path: Path, change) -> None:
    """The checkpoint at `path` with `change` applied to its record (a dict) in place."""

    def edit(arrays):
        record = json.loads(bytes(arrays["record"]).decode())
        change(record)
        arrays["record"] = np.frombuffer(json.dumps(record).encode(), np.uint8)

    _rewrite(path, edit)


def test_resume_refuses_a_checkpoint_of_other_code_or_of_no_record(tmp_path, capsys):
    out = tmp_path / "run"
    interrupted_run(out, [])
    path = out / outdir.CHECKPOINT

    _rewrite_record(path, lambda record: record["versions"].update(jax="0.0.1"))
    code, line, _ = resume(out, capsys)
    assert code == 2 and "written by other code (jax 0.0.1 wrote it, this is jax" in line, line
    interrupted_run(out, [])

    def other_model(record):
        assert record["model_code"] == provenance.model_code()
        record["model_code"] = "0123456789ab"

    _rewrite_record(path, other_model)
    code, line, _ = resume(out, capsys)
    assert code == 2 and f"(model code 0123456789ab wrote it, this is model code {provenance.model_code()})" in line
    _rewrite(path, lambda arrays: arrays.pop("record"))
    code, line, _ = resume(out, capsys)
    assert code == 2 and "earlier version, which did not record its run's config" in line, line


def test_resume_refuses_a_checkpoint_past_the_configs_generations(tmp_path, capsys):
    out = tmp_path / "run"
    interrupted_run(out, [])
    _rewrite(out / outdir.CHECKPOINT, lambda arrays: arrays.update(generation=arrays["generation"] + 5))
    code, line, _ = resume(out, capsys)
    assert code == 2 and "at generation 5, past this config's optimiser.generations = 2" in line, line


def test_the_loader_checks_shapes_too(tmp_path):
    cfg, other = load_experiment(SMOKE, BASE), load_experiment(SMOKE, BASE + ["optimiser.population=16"])
    checkpoint.save_checkpoint(tmp_path / "c.npz", init_evolution(run_plan(other)), [], other)
    with pytest.raises(ConfigError, match=r"not a checkpoint of this config: .*\(2, 16, 9, 15\)"):
        checkpoint.load_checkpoint(tmp_path / "c.npz", cfg)


def test_the_fingerprint_leaves_out_what_cannot_change_the_evolution():
    cfg = clean(to_dict(load_experiment(SMOKE, BASE)))
    later = clean(to_dict(load_experiment(SMOKE, ["optimiser.generations=9", "evaluation.test_trials=5", "name=x"])))
    assert checkpoint.mismatch(later, cfg) is None
    sweep = clean(to_dict(load_experiment(SMOKE, BASE + ["sweep=[{seed: 0}, {seed: 5}]"])))
    assert checkpoint.mismatch(sweep, cfg).startswith("sweep is [")
