"""Every bad input is one line naming what to fix, exit code 2, before anything is compiled or written.

Each case calls a command's `main` in this process, watching JAX's compile events and the output folder."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import jax
import pytest

from mjx_khepera._src.cli.benchmark import main as bench_main
from mjx_khepera._src.cli.run import main as run_main
from mjx_khepera._src.experiment.load import load_experiment
from pde.benchmarks import main as pde_main

COMPILES: list[str] = []
jax.monitoring.register_event_duration_secs_listener(
    lambda name, *args, **kwargs: COMPILES.append(name) if name.endswith("backend_compile_duration") else None
)
SMOKE = str(Path(__file__).parents[2] / "configs" / "smoke.yaml")
PHOTOTAXIS = str(Path(__file__).parents[2] / "configs" / "phototaxis.yaml")  # it sets PDE's params (Table 1)
# 9 ** 9 = 387 million values in 300 bytes once the aliases are expanded ("a billion laughs")
ALIASES = (
    "a0: &a0 [x, x, x, x, x, x, x, x, x]\n"
    + "".join(f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]\n" for i in range(1, 9))
    + "optimiser: {generations: *a8}\n"
).encode()

# (--set overrides, words the message must hold)
BAD_SETTINGS = [
    (["optimiser.generatoins=3"], ["config.optimiser", "unknown key", "generatoins"]),
    (["env.sim.episode_s=long"], ["env.sim.episode_s", "number"]),
    (["env.sim.episode_s=0.01"], ["env.sim.episode_s", "shorter than one control period"]),
    (["env.sim.episode_s=.nan"], ["env.sim.episode_s", "positive"]),
    (["env.sim.noise=1"], ["env.sim.noise", "true or false"]),
    (["env.arena.obstacles=[{center: [.nan, 0.3], half_size: [0.02, 0.02]}]"], ["obstacles[0].center[0]", "finite"]),
    (["env.arena.start_poses.CO=[0.0, 0.0, .nan]"], ["start_poses.CO[2]", "finite"]),
    (["env.arena.start=MIDDLE"], ["env.arena.start", "MIDDLE"]),
    (["optimiser.algorithm=es", "optimiser.params.sigma=.nan"], ["optimiser.params.sigma", "positive"]),
    (["optimiser.params.crossover_rate=1.5"], ["optimiser.params.crossover_rate", "[0, 1]"]),
    (["optimiser.mutation_rate=.nan"], ["optimiser.params.mutation_rate", "[0, 1]"]),  # the old key: the new named
    (["optimiser.params.sigma=0.1"], ["optimiser.params", "'sigma'", "not a param of pde", "crossover_rate"]),
    (["optimiser.population=2"], ["optimiser.population", "at least 3"]),
    (["optimiser.generations=0"], ["optimiser.generations", ">= 1"]),
    (["optimiser.repeats=0"], ["optimiser.repeats", ">= 1"]),
    (["optimiser.episodes_per_evaluation=0"], ["optimiser.episodes_per_evaluation", ">= 1"]),
    (["optimiser.start_sampling=sometimes"], ["optimiser.start_sampling", "sometimes"]),
    (["optimiser.algorithm=cmaes"], ["optimiser.algorithm", "registered algorithm", "weighted_de"]),
    (["optimiser.algorithm=es", "optimiser.population=11"], ["optimiser.population", "even"]),
    (["env.task.behaviour=dancing"], ["env.task.behaviour", "registered task", "phototaxis"]),
    (["env.controller.hidden_activation=relu"], ["env.controller.hidden_activation", "relu"]),
    (["env.controller.num_hidden=0"], ["env.controller.num_hidden", "[1, 256]"]),
    (["env.robot.wall_contact=sticky"], ["env.robot.wall_contact", "sticky"]),
    (["env.robot.max_wheel_speed=300"], ["env.robot.max_wheel_speed", "pass through walls"]),
    (["env.sim.timestep=2.0", "env.sim.control_period=2.0"], ["env.sim.timestep", "pass through walls"]),
    (["env.sim.control_period=0.05"], ["env.sim.control_period", "multiple"]),
    (["env.robot.slip_noise=2"], ["env.robot.slip_noise", "[0.0, 1.0]"]),
    (["env.robot.axle_length=1.5"], ["env.robot.axle_length", "inside the body", "1.5"]),
    (["env.robot.body_radius=0.3"], ["env.robot.body_radius", "a quarter of the arena"]),
    (["env.robot.wheel_radius=0.05"], ["env.robot.wheel_radius", "at most the body's radius"]),
    (["optimiser.params={max_rounds: 0}"], ["optimiser.params.max_rounds", "[1, 100]"]),
    (["optimiser.params={acceptance: sometimes}"], ["optimiser.params.acceptance", "dominates"]),
    (["env.robot.max_acceleration=-10"], ["env.robot.max_acceleration", "positive"]),
    (["env.sensors.light_attenuation=[0, 0, 0]"], ["env.sensors.light_attenuation", "not all zero"]),
    (["env.sensors.ir_table=[[0.0, 1023.0, 0.0]]"], ["env.sensors.ir_table", "two rows"]),
    (["env.sensors.rf_range=-0.3"], ["env.sensors.rf_range", "positive"]),
    (["env.task.light_sensors=[]"], ["env.task.light_sensors", "0..7"]),
    (["env.task.success_radius=-1"], ["env.task.success_radius", "positive"]),
    (["env.task.speed_reading=odometer"], ["env.task.speed_reading", "odometer"]),
    (["optimiser.params={min_parents: 2}"], ["optimiser.params.min_parents", "three parents"]),
    (["evaluation.moving_source_period_s=.nan"], ["evaluation.moving_source_period_s", "positive"]),
    (["evaluation.test_controllers=all"], ["evaluation.test_controllers", "all"]),
    (["evaluation.robustness=[flying]"], ["evaluation.robustness", "flying"]),
    (["evaluation.start_positions=[XX]"], ["evaluation.start_positions", "XX"]),
    (["validity.max_diverged_fraction=2"], ["validity.max_diverged_fraction", "[0.0, 1.0]"]),
    (["output.checkpoint_every=0"], ["output.checkpoint_every", ">= 1"]),
    (["optimiser.generations_per_call=0"], ["optimiser.generations_per_call", ">= 1"]),
    (["env.sim.scan_unroll=0"], ["env.sim.scan_unroll", "[1, 100]"]),
    (["env.sim.scan_unroll=1000"], ["env.sim.scan_unroll", "[1, 100]"]),
    (["env.sim.episode_s=1.0e+9"], ["env.sim.episode_s", "31,250,000,000 physics steps", "1,000,000"]),
    (["env.sim.episode_s=1e9"], ["env.sim.episode_s", "physics steps"]),  # a number, as in YAML 1.2
    (["optimiser.generations=1e9"], ["optimiser.generations", "integer", "float 1000000000.0"]),
    (["optimiser.generations=2000000"], ["optimiser.generations", "at most 1,000,000"]),
    (["evaluation.test_trials=100000"], ["evaluation.test_trials", "at most 10,000"]),
    (["output.record_every=10000000"], ["output.record_every", "at most"]),
    (["evaluation.moving_source_period_s=1e6"], ["evaluation.moving_source_period_s", "moving source's episode"]),
    (["optimiser.population=10000", "evaluation.robustness_trials=10000"], ["the tests'", "GB"]),
    (["env.arena.obstacles=[{center: [0.0, -0.42], half_size: [0.05, 0.05]}]"], ["obstacles[0]", "covers the source"]),
    (["sweep=[{env.sim.episode_s: 3.2}]"], ["config.sweep[0]", "cannot be swept", "env.sim.episode_s"]),
    (["sweep=[{seed: 1}, {env.controller.hidden_activation: relu}]"], ["config.sweep[1]", "hidden_activation"]),
    (["sweep=[1, 2]"], ["config.sweep", "mapping"]),
    (["optimiser.population=1000000", "optimiser.repeats=20"], ["GB", "optimiser.population"]),
    (["optimiser.population=10000000"], ["optimiser.population", "at most 1,000,000"]),
    (["optimiser.generations"], ["KEY=VALUE"]),
    (["optimiser.generations=[1, 2"], ["--set", "not valid YAML"]),
    (["devices=-1"], ["config.devices", ">= 0"]),
    (["devices=64"], ["devices", "available"]),
    (["seed=-1"], ["config.seed", "[0, 2147473647]", "-1"]),
    (["seed=9223372036854775808"], ["config.seed", "2**31"]),
    (["seed=2147480000"], ["config.seed", "seed + 10000"]),
    (["sweep=[{seed: 0}, {seed: -5}]"], ["config.sweep[1]", "config.seed"]),
    (["evaluation.start_positions=[]"], ["evaluation.start_positions", "empty while the start_positions test is on"]),
    (["evaluation.moving_source=[]"], ["evaluation.moving_source", "empty"]),
    (["evaluation.moving_source_period_s=0.01"], ["evaluation.moving_source_period_s", "control period"]),
    (["optimiser.min_hidden=99"], ["optimiser.min_hidden", "env.controller.num_hidden"]),
    (["output.record_every=-1"], ["output.record_every", ">= 1"]),
    (["name=../../outside"], ["config.name", "plain name"]),
    (["name=.hidden"], ["config.name"]),
    (["a.b.c.d.e.f.g.h.i.j.k.l.m.n.o.p.q=1"], ["more than 16 parts"]),
    (["optimiser.generations=" + "[" * 40 + "]" * 40], ["--set", "nested deeper than 32"]),
    (["optimiser.generations=2026-12-17"], ["optimiser.generations", "integer", "'2026-12-17'"]),
    (["optimiser.generations=!!binary aGk="], ["--set", "not plain data"]),
    ([".generations=3"], ["KEY=VALUE", "e.g. optimiser.generations=20"]),
    (["env.robot.body_mass=1e-30"], ["env.robot.body_mass", "at least 0.0001 kg"]),  # MuJoCo's traceback before
    (["env.sensors.light_intensity=1e300"], ["env.sensors.light_intensity", "float32", "1e+300"]),  # inf in float32
    (["sweep=[{seed: 1}, {seed: 1}]"], ["config.sweep[1]", "the same as sweep[0]"]),
    (["optimiser.refill_rounds_per_call=0"], ["optimiser.refill_rounds_per_call", ">= 1"]),
    (["env.sim.noise_block=0"], ["env.sim.noise_block", "[1, 100]"]),
]


def run(argv: list[str], capsys) -> tuple[int, str]:
    before = len(COMPILES)
    code = run_main([*argv, "--no-cache"])  # the persistent cache stays off in the test process
    err = capsys.readouterr().err
    assert len(COMPILES) == before, "a bad input must fail before anything is compiled"
    return code, err


def error_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.startswith("error:")]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


@pytest.mark.parametrize("overrides, words", BAD_SETTINGS, ids=[" ".join(o)[:40] for o, _ in BAD_SETTINGS])
def test_bad_settings_name_the_key(overrides, words, tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["--config", SMOKE, "--out", str(out), "--quiet"] + [a for o in overrides for a in ("--set", o)]
    code, err = run(argv, capsys)
    line = error_line(err)
    assert code == 2
    for word in words:
        assert word in line, line
    assert not out.exists(), "nothing may be written"


def _file(tmp_path: Path, name: str, content: bytes) -> str:
    path = tmp_path / name
    path.write_bytes(content)
    return str(path)


@pytest.mark.parametrize(
    "content, words",
    [
        (b"", ["empty", "--config"]),
        (b"\x89PNG\x00\xff\xfe", ["not a text file"]),
        (b"optimiser: [1, 2", ["not valid YAML"]),
        (b"- 1\n- 2\n", ["top level must be a mapping"]),
        (b"optimiser:\n  generatoins: 3\n", ["unknown key", "generatoins"]),
        (b"optimiser:\n  generations: 4\noptimiser:\n  generations: 1000\n", ["'optimiser' is given twice", "line 1"]),
        (b"optimiser: {generations: 4, generations: 5}\n", ["'generations' is given twice"]),
        (ALIASES, ["more than 100000 values once its aliases are expanded"]),
        (b"a: [" + b"1," * 110_000 + b"1]\n", ["more than 100000 values", "line 1"]),
        (b"a: [" + b"1," * 150_000 + b"1]\n", ["300,007 bytes, more than a config's 262,144"]),
        (b"optimiser: " + b"[" * 5000 + b"]" * 5000 + b"\n", ["nested deeper than 32"]),
        (b"a: &a [*a]\n", ["alias refers to a value that contains it"]),
        (b"seed: " + b"9" * 5000 + b"\n", ["not a usable config", "digits"]),
        (b"{1: 2, a: 3}\n", ["unknown key", "1"]),
    ],
    ids=[
        "empty",
        "binary",
        "malformed",
        "a list",
        "a typo",
        "twice",
        "twice inline",
        "aliases",
        "many values",
        "too large",
        "deep",
        "recursive",
        "huge int",
        "mixed keys",
    ],  # fmt: skip
)
def test_bad_config_files_say_so(content, words, tmp_path, capsys):
    out = tmp_path / "out"
    start = time.perf_counter()
    code, err = run(["--config", _file(tmp_path, "bad.yaml", content), "--out", str(out)], capsys)
    line = error_line(err)
    assert code == 2 and all(word in line for word in words), line
    # Refused while reading, never after minutes of parsing (the 5 MB file of before: 54 s); 16.5 s for the largest
    # here on the 2-core CPU under a full load of other jobs.
    assert not out.exists() and time.perf_counter() - start < 30


def test_another_algorithm_says_how_to_leave_the_configs_params_behind(tmp_path, capsys):
    argv = ["--config", PHOTOTAXIS, "--out", str(tmp_path / "out"), "--quiet", "--set", "optimiser.algorithm=es"]
    code, err = run(argv, capsys)
    line = error_line(err)
    assert code == 2 and "'crossover_rate'" in line and "not a param of es" in line
    assert "--set 'optimiser.params={}' starts from es's" in line
    cfg = load_experiment(PHOTOTAXIS, ["optimiser.algorithm=es", "optimiser.params={}"])  # the hint's command loads
    assert set(cfg.optimiser.params) == {"sigma", "learning_rate", "weight_decay"}


def test_missing_config_file(tmp_path, capsys):
    code, err = run(["--config", str(tmp_path / "nope.yaml"), "--out", str(tmp_path / "out")], capsys)
    assert code == 2 and "not found" in error_line(err)
    code, err = run(["--config", str(tmp_path), "--out", str(tmp_path / "out")], capsys)
    assert code == 2 and f"--config {tmp_path}: is a folder; name a YAML file" in error_line(err)
    code, err = run(["--config", "/dev/zero", "--out", str(tmp_path / "out")], capsys)
    assert code == 2 and "--config /dev/zero: is a device, not a YAML file" in error_line(err)
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    code, err = run(["--config", str(fifo), "--out", str(tmp_path / "out")], capsys)
    assert code == 2 and "is a FIFO, not a YAML file" in error_line(err) and "did you mean" not in err


@pytest.mark.parametrize(
    "flags, words",
    [
        (["--coordinator", "nohost:abc", "--num-processes", "2", "--process-id", "0"], ["HOST:PORT", "[1, 65535]"]),
        (["--coordinator", "localhost:1"], ["--num-processes", ">= 1", "None"]),
        (["--coordinator", "localhost:1", "--num-processes", "2"], ["--process-id", "[0, 1]", "None"]),
        (["--coordinator", "localhost:1", "--num-processes", "2", "--process-id", "2"], ["--process-id", "got 2"]),
        (["--process-id", "-5", "--num-processes", "0"], ["--num-processes and --process-id", "only with"]),
        (["--coordinator", "nohost.invalid:1234", "--num-processes", "2", "--process-id", "1"], ["not known here"]),
        (
            ["--coordinator", "localhost:1", "--num-processes", "2", "--process-id", "1", "--coordinator-timeout", "0"],
            ["--coordinator-timeout", "at least 1 s"],
        ),  # fmt: skip
    ],
    ids=["bad port", "no count", "no id", "id out of range", "no coordinator", "unknown host", "no timeout"],
)
def test_multi_host_flags_are_checked_together(flags, words, tmp_path, capsys):
    code, err = run(["--config", SMOKE, "--out", str(tmp_path / "out"), *flags], capsys)
    line = error_line(err)
    assert code == 2 and all(word in line for word in words), line
    assert not (tmp_path / "out").exists()


def test_an_unreachable_coordinator_is_one_line_within_its_timeout(tmp_path):
    import subprocess
    import sys

    start = time.perf_counter()
    argv = ["--coordinator", "localhost:1", "--num-processes", "2", "--process-id", "1", "--coordinator-timeout", "2"]
    done = subprocess.run(
        [sys.executable, "-m", "mjx_khepera.run", "--config", SMOKE, "--out", str(tmp_path / "out"), *argv],
        capture_output=True,
        text=True,
        timeout=120,
    )
    line = error_line(done.stderr)
    assert done.returncode == 1 and "did not answer within 2 s (--coordinator-timeout)" in line, done.stderr
    assert time.perf_counter() - start < 60 and not (tmp_path / "out").exists()


def test_an_empty_out_is_refused_not_read_as_the_current_folder(capsys):
    code, err = run(["--config", SMOKE, "--out", ""], capsys)
    assert code == 2 and "--out: empty" in error_line(err)


def test_an_out_below_a_file_names_the_file(tmp_path, capsys):
    code, err = run(["--config", SMOKE, "--out", str(Path(_file(tmp_path, "afile", b"x")) / "sub")], capsys)
    assert code == 1 and "afile: is a file, where a folder would have to be" in error_line(err)


def test_a_config_value_that_is_no_section_is_named_in_the_file(tmp_path, capsys):
    config = _file(tmp_path, "scalar_env.yaml", b"env: 5\n")
    code, err = run(["--config", config, "--set", "env.sim.episode_s=0.64"], capsys)
    assert code == 2 and "the config's env is 5, not a section" in error_line(err)


def test_an_out_that_is_a_file(tmp_path, capsys):
    code, err = run(["--config", SMOKE, "--out", _file(tmp_path, "taken", b"x")], capsys)
    assert code == 2 and "not a folder" in error_line(err)


def test_an_out_where_nothing_can_be_created_is_a_file_system_fault(capsys):
    # /proc refuses new folders even to root, for whom os.access says yes
    code, err = run(["--config", SMOKE, "--out", "/proc/mjx_khepera_nope/run"], capsys)
    line = error_line(err)
    assert code == 1 and line == "error: /proc: nothing can be written here (no permission: choose another --out); "\
        "nothing was written", line  # fmt: skip


def test_a_dangling_symlink_out_is_named(tmp_path, capsys):
    (tmp_path / "link").symlink_to(tmp_path / "gone")
    code, err = run(["--config", SMOKE, "--out", str(tmp_path / "link")], capsys)
    line = error_line(err)
    assert code == 2 and f"a symbolic link to {tmp_path / 'gone'}, which does not exist" in line, line
    assert "run:" not in line and not (tmp_path / "gone").exists()


def test_an_unwritable_compilation_cache_is_one_note(monkeypatch, capsys):
    from mjx_khepera._src.compile_cache import enable_compilation_cache

    monkeypatch.setenv("MJX_KHEPERA_CACHE", "/proc/mjx_khepera_nope/jax")
    assert enable_compilation_cache() is None
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("note: the compilation cache /proc/mjx_khepera_nope/jax cannot")


def _run_folder(out: Path, files: dict[str, bytes]) -> None:
    """A folder as this toolkit's run leaves it: its marker listing `files`."""
    from mjx_khepera._src.experiment import outdir
    from mjx_khepera._src.files import atomic

    with outdir.hold(out, outdir.RUN, None):
        for name, content in files.items():
            atomic(out / name, lambda tmp, content=content: tmp.write_bytes(content))


def test_finished_results_are_never_overwritten_without_asking(tmp_path, capsys):
    out = tmp_path / "done"
    _run_folder(out, {"summary.json": b"{}", "config.json": b"{}"})
    code, err = run(["--config", SMOKE, "--out", str(out)], capsys)
    line = error_line(err)
    assert code == 2 and "holds a finished run's results (summary.json)" in line, line
    assert line.endswith(f"run: mjx-khepera run --config {SMOKE} --out {out} --no-cache --overwrite")
    assert (out / "summary.json").read_text() == "{}"


@pytest.mark.parametrize(
    "files, extra, words",
    [
        ({"summary.json": b"{}"}, [], ["holds summary.json but no checkpoint.npz", "--overwrite"]),
        ({"checkpoint.npz": b"PK\x03\x04truncated"}, [], ["no config.json", "--overwrite"]),
        ({"checkpoint.npz": b"x", "config.json": b"{"}, [], ["not valid JSON"]),
        ({"checkpoint.npz": b"x", "config.json": b"[]"}, [], ["not a run's config"]),
        ({"config.json": b'{"seed": 5}'}, [], ["started with another config", "killed before its first checkpoint"]),
        ({"checkpoint.npz": b"x", "config.json": b"{}"}, ["--overwrite"], ["--resume and --overwrite"]),
    ],
    ids=["no checkpoint", "no config", "bad config json", "config a list", "another config", "resume and overwrite"],
)
def test_resume_says_why_it_cannot(files, extra, words, tmp_path, capsys):
    out = tmp_path / "run"
    _run_folder(out, files)
    code, err = run(["--config", SMOKE, "--out", str(out), "--resume", *extra], capsys)
    line = error_line(err)
    assert code == 2 and all(word in line for word in words), line
    assert {name: (out / name).read_bytes() for name in files} == files


def test_the_error_messages_example_key_is_valid():
    from mjx_khepera._src.config.serialise import EXAMPLE
    from mjx_khepera._src.experiment import load_experiment

    assert load_experiment(SMOKE, [EXAMPLE]).optimiser.generations == 20


def test_resume_names_the_differing_keys_and_ignores_the_device_count(tmp_path, capsys):
    from mjx_khepera._src.config import to_dict
    from mjx_khepera._src.experiment import load_experiment
    from mjx_khepera._src.files import clean

    out = tmp_path / "run"
    out.mkdir()
    saved = clean(to_dict(load_experiment(SMOKE, ["devices=1"])))
    (out / "config.json").write_text(json.dumps(saved))
    (out / "checkpoint.npz").write_bytes(b"not a zip")
    code, err = run(["--config", SMOKE, "--out", str(out), "--resume", "--set", "optimiser.mutation_rate=0.2"], capsys)
    line = error_line(err)
    assert code == 2 and "optimiser.params.mutation_rate" in line and "devices" not in line
    code, err = run(["--config", SMOKE, "--out", str(out), "--resume", "--devices", "0"], capsys)  # only devices
    line = error_line(err)
    assert code == 2 and "corrupt" in line and "--overwrite" in line  # past the config check: the checkpoint
    code, err = run(["--config", SMOKE, "--out", str(out), "--resume", "--set", "optimiser.generations_per_call=5"],
                    capsys)  # fmt: skip
    assert code == 2 and "corrupt" in error_line(err)  # result-neutral too
    for lever in ("optimiser.refill_rounds_per_call=1", "env.sim.noise_block=16"):  # they have changed a last bit
        code, err = run(["--config", SMOKE, "--out", str(out), "--resume", "--set", lever], capsys)
        assert code == 2 and lever.split("=")[0] in error_line(err), lever


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--population", "2"], ["--population", ">= 3"]),
        (["--generations", "0"], ["--generations", ">= 1"]),
        (["--runs", "0"], ["--runs", ">= 1"]),
        (["--progress-every", "0"], ["--progress-every"]),
        (["--reference", "nan", "nan"], ["--reference", "finite"]),
        (["--set", "crossover_rate=1.5"], ["crossover_rate", "[0, 1]"]),
    ],
)
def test_pde_benchmarks_bad_flags(argv, words, tmp_path, capsys):
    before = len(COMPILES)
    with pytest.raises(SystemExit) as stop:
        pde_main(argv + ["--json", str(tmp_path / "z.json")])
    err = capsys.readouterr().err
    assert stop.value.code == 2 and all(word in err for word in words), err
    assert len(COMPILES) == before and not (tmp_path / "z.json").exists()


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--batches", "0"], ["--batches", "[1, 1000000]"]),
        (["--batches", "100000000000000000000"], ["--batches", "[1, 1000000]"]),
        (["--quick", "--batches", "0"], ["--batches", "[1, 1000000]"]),  # --quick replaces the sizes, not the check
        (["--batches", "3x"], ["--batches", "whole numbers"]),
        (["--reps", "0"], ["--reps", ">= 1"]),
        (["--out", "FILE/b.json"], ["--out", "not a writable folder"]),
        (["--out", "/proc/mjx_khepera_nope/b.json"], ["--out", "/proc is not a writable folder"]),
        (["--set", "sim.episode_s=-1"], ["env.sim.episode_s"]),
        (["--variants", "garbage"], ["--variants 'garbage'", "NAME:KEY=VALUE"]),
        (["--variants", "v:opt.nosuch=1"], ["opt.nosuch", "not a numeric MuJoCo option"]),
        (["--variants", "v:opt.disable=bogus"], ["'bogus' is not a MuJoCo disable flag"]),
        (["--variants", "v:opt.timestep=abc"], ["opt.timestep=abc", "not a number"]),
        (["--variants", "v:sim.nosuch=1"], ["--variants v", "env.sim", "nosuch"]),
        (["--variants", "a:sim.noise=false;a:sim.noise=true"], ["'a' is given twice"]),
    ],
)
def test_bench_bad_flags(argv, words, tmp_path, capsys):
    before = len(COMPILES)
    (tmp_path / "FILE").write_text("a file, not a folder")
    argv = [str(tmp_path / a) if a.startswith("FILE") else a for a in argv]
    argv = argv if "--out" in argv else argv + ["--out", str(tmp_path / "b.json")]
    with pytest.raises(SystemExit) as stop:
        bench_main(argv)
    err = capsys.readouterr().err
    assert stop.value.code == 2 and all(word in err for word in words), err
    assert len(COMPILES) == before and not (tmp_path / "b.json").exists()


def test_a_checkpoint_that_is_a_folder_is_named_as_one(tmp_path, capsys):
    out = tmp_path / "run"
    _run_folder(out, {"config.json": b"{}", "generations.csv": b"generation\n"})
    (out / "checkpoint.npz").mkdir()
    code, err = run(["--config", SMOKE, "--out", str(out), "--resume"], capsys)
    line = error_line(err)
    assert code == 2 and "checkpoint.npz is a folder, not a checkpoint" in line and "--overwrite" in line, line
    assert "no checkpoint.npz" not in line and (out / "checkpoint.npz").is_dir()
