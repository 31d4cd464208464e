"""The public API checks its arguments where they come in: a wrong one is a TypeError or ValueError naming the
argument, what it must be and what was given, before anything is compiled; registries refuse to replace a name
silently. One environment (no compile: every call here fails at the edge)."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import pytest

import mjx_khepera
from mjx_khepera._src.tasks import TASKS

COMPILES: list[str] = []
jax.monitoring.register_event_duration_secs_listener(
    lambda name, *args, **kwargs: COMPILES.append(name) if name.endswith("backend_compile_duration") else None
)


@pytest.fixture(scope="module")
def env():
    return mjx_khepera.make("rf_localization", sim__episode_s=0.64)


@pytest.fixture(scope="module")
def genomes(env):
    return env.init_population(jax.random.key(0), 4)


def calls(env, genomes):
    """(call, exception, words the message must hold)."""
    key = jax.random.key(1)
    wrong_inputs = genomes._replace(w_in=genomes.w_in[..., :3, :])
    state, two_keys, three, two = env.reset(key), jax.random.split(key, 2), jnp.zeros(3), jnp.zeros(2)
    int_genomes = genomes._replace(w_in=genomes.w_in.astype(jnp.int32))
    float_mask = genomes._replace(hidden_mask=genomes.w_out[:, :, 0])
    nan_command, int_command = jnp.array([jnp.nan, 0.5]), jnp.array([1, 0])
    nan_genomes = genomes._replace(w_in=genomes.w_in.at[0, 0, 0].set(jnp.nan))
    two_worlds, one = mjx_khepera.stack_worlds([env.world(), env.world()]), jax.tree.map(lambda x: x[0], genomes)
    return [
        (lambda: env.evaluate(key, genomes, worlds="TL"), TypeError, ["evaluate: worlds", "a World", "str 'TL'"]),
        (lambda: env.evaluate(key, genomes, worlds=two_worlds), ValueError, ["worlds", "(4,)", "shape (2,)"]),
        (lambda: env.reset(key, world="TL"), TypeError, ["reset: world", "a World"]),
        (lambda: env.reset(key, world=two_worlds), ValueError, ["reset: world", "one world", "(2,)"]),
        (lambda: env.act(one, three), ValueError, ["act: inputs", "(..., 9)", "shape (3,)"]),
        (lambda: env.act(one.w_in, state.obs), TypeError, ["act: genomes", "MaskedNetwork"]),
        (lambda: env.step(key, state, [0.5, 0.5]), ValueError, ["command", "an array", "list"]),
        (lambda: mjx_khepera.check("x"), TypeError, ["check: cfg", "ExperimentConfig", "str 'x'"]),
        (lambda: mjx_khepera.make("phototaxis", sim__episode_s=float("nan")), ValueError, ["episode_s", "nan"]),
        (lambda: env.evaluate(key, wrong_inputs), ValueError, ["genomes.w_in", "(4, 9, 15)", "(4, 3, 15)"]),
        (lambda: env.evaluate(key, genomes.w_in), TypeError, ["genomes", "MaskedNetwork"]),
        (lambda: env.evaluate({"seed": 0}, genomes), TypeError, ["key", "jax.random.key(0)", "dict"]),
        (lambda: env.evaluate(3, genomes), TypeError, ["key", "int 3"]),
        (lambda: env.evaluate(two_keys, genomes), TypeError, ["key", "shape (2,)"]),
        (lambda: env.evaluate(key, genomes, record_every=-1), ValueError, ["record_every", ">= 0", "-1"]),
        (lambda: env.evaluate(key, genomes, record_every=1.5), TypeError, ["record_every", "integer"]),
        (lambda: env.step(key, state, three), ValueError, ["command", "(2,)", "(3,)"]),
        (lambda: env.step(key, state, nan_command), ValueError, ["command", "finite", "nan"]),
        (lambda: env.step(key, state, int_command), TypeError, ["command", "floating point", "int32"]),
        (lambda: env.evaluate(key, int_genomes), TypeError, ["genomes.w_in", "floating point", "int32"]),
        (
            lambda: env.evaluate(key, float_mask),
            TypeError,
            ["genomes.hidden_mask", "booleans", "float32"],
        ),  # fmt: skip
        (lambda: env.step(key, {"state": 1}, two), TypeError, ["state", "a State"]),
        (lambda: env.init_population(key, 4, min_hidden=99), ValueError, ["min_hidden", "[0, 15]", "99"]),
        (lambda: env.init_population(key, 0), ValueError, ["size", "[1, 1000000]"]),
        (lambda: env.init_population(key, 10**12), ValueError, ["size", "[1, 1000000]", "1000000000000"]),
        (lambda: env.evaluate(key, nan_genomes), ValueError, ["genomes.w_in", "finite"]),
        (lambda: env.init_population(7, 4), TypeError, ["init_population: key"]),
        (lambda: mjx_khepera.make(3), TypeError, ["make: task", "int 3"]),
        (lambda: mjx_khepera.make("dancing"), ValueError, ["make: task", "'dancing'", "phototaxis"]),
        (lambda: mjx_khepera.make("phototaxis", sim__episode_s="long"), ValueError, ["env.sim.episode_s"]),
        (lambda: mjx_khepera.make("rf"), ValueError, ["did you mean 'rf_localization'?"]),
        (lambda: mjx_khepera.make("phototaxis", episode_s=3.0), ValueError, ["did you mean sim__episode_s?"]),
        (
            lambda: mjx_khepera.make("phototaxis", task__behaviour="rf_localization"),
            ValueError,
            ["would swap the task 'phototaxis'", "make('rf_localization')"],
        ),  # fmt: skip
    ]


def test_every_wrong_argument_is_named_before_anything_compiles(env, genomes):
    cases = calls(env, genomes)  # their arguments made (which compiles small programs)
    before = len(COMPILES)
    for call, error, words in cases:
        with pytest.raises(error) as raised:
            call()
        message = str(raised.value)
        assert all(word in message for word in words), message
    assert len(COMPILES) == before


def test_registering_a_taken_name_needs_replace(env):
    original = TASKS["phototaxis"]
    with pytest.raises(ValueError, match="registered already; pass replace=True"):
        mjx_khepera.register_task(dataclasses.replace(original))
    with pytest.raises(TypeError, match="must be a Task"):
        mjx_khepera.register_task({"name": "mine"})
    try:
        assert mjx_khepera.register_task(dataclasses.replace(original, source_label="x"), replace=True) is not original
        assert TASKS["phototaxis"].source_label == "x"
    finally:
        mjx_khepera.register_task(original, replace=True)
    pde_entry = mjx_khepera.ALGORITHMS["pde"]
    with pytest.raises(ValueError, match="algorithm 'pde' is registered already"):
        mjx_khepera.register_algorithm(dataclasses.replace(pde_entry))


def test_repr_is_short(env):
    text = repr(env)
    assert len(text) < 200 and "rf_localization" in text and "hidden=15" in text


def test_registries_refuse_a_malformed_entry():
    pde_entry, task = mjx_khepera.ALGORITHMS["pde"], TASKS["phototaxis"]
    for bad, words in [
        ({"algorithm": None}, "must be a pde.algorithm.Algorithm"),
        ({"label": ""}, "label must be a non-empty string"),
        ({"bounds": {"sigma": "unit"}}, "bounds names ['sigma'], not fields of its params"),
        ({"bounds": {"crossover_rate": "small"}}, "not among ['non_negative', 'positive', 'unit']"),
        ({"algorithm": pde_entry.algorithm._replace(population_of="survivors")}, "population_of must be callable"),
        ({"check": None}, "check must be callable"),
    ]:
        with pytest.raises((TypeError, ValueError)) as raised:
            mjx_khepera.register_algorithm(dataclasses.replace(pde_entry, name="mine", **bad))
        assert words in str(raised.value) and "'mine'" in str(raised.value)
    for bad, words in [({"num_inputs": 0}, "num_inputs must be an integer >= 1"), ({"score": 3}, "score must be")]:
        with pytest.raises(TypeError, match=words):
            mjx_khepera.register_task(dataclasses.replace(task, name="mine", **bad))
    assert "mine" not in mjx_khepera.ALGORITHMS and "mine" not in TASKS


def test_read_summary_takes_a_run_folder_or_its_file(tmp_path):
    folder = "results/ablation/phototaxis_control_32ms"
    assert mjx_khepera.read_summary(folder) == mjx_khepera.read_summary(f"{folder}/summary.json")
    with pytest.raises(ValueError, match="no summary.json there"):
        mjx_khepera.read_summary(tmp_path)
    with pytest.raises(ValueError, match="not found"):
        mjx_khepera.read_summary(tmp_path / "nowhere")


def test_load_experiment_takes_a_list_of_overrides():
    with pytest.raises(TypeError, match=r"overrides must be a list of 'KEY=VALUE' strings.*got str"):
        mjx_khepera.load_experiment("configs/smoke.yaml", "optimiser.generations=2")
    with pytest.raises(TypeError, match="path must be a file name"):
        mjx_khepera.load_experiment(3)
    cfg = mjx_khepera.load_experiment("configs/smoke.yaml", ("optimiser.generations=2",))
    assert cfg.optimiser.generations == 2


def test_run_experiment_names_a_wrong_argument(tmp_path):
    cfg = mjx_khepera.load_experiment("configs/smoke.yaml")
    for args, words in [
        (("configs/smoke.yaml", tmp_path / "a"), "cfg must be an ExperimentConfig (load a config file first"),
        ((cfg, 3), "out must be a folder's path"),
        ((cfg, tmp_path / "b", "no"), "resume must be True or False, got str 'no'"),
    ]:
        with pytest.raises(TypeError, match=None) as raised:
            mjx_khepera.run_experiment(*args)
        assert words in str(raised.value)
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


@pytest.mark.parametrize("stop_after", [0, -1, 1.5, True])
def test_stop_after_is_a_number_of_generations(stop_after, tmp_path):
    cfg = mjx_khepera.load_experiment("configs/smoke.yaml")
    with pytest.raises(ValueError, match="stop_after must be a whole number of generations >= 1"):
        mjx_khepera.run_experiment(cfg, tmp_path / "run", stop_after=stop_after)
    assert not (tmp_path / "run").exists()


def test_bench_quick_names_each_flag_it_replaces(capsys):
    from mjx_khepera._src.cli.benchmark import build_parser, quick_args

    parser = build_parser()
    args = quick_args(parser.parse_args(["--quick", "--members", "2", "--variants", "v:sim.noise=false"]), parser)
    err = capsys.readouterr().err
    assert args.members == 15 and args.variants == ""
    assert "--quick replaces" in err and "--members 2 -> 15" in err and "--variants 'v:sim.noise=false' -> ''" in err


def test_a_report_gives_the_episode_as_simulated_where_episode_s_was_rounded():
    from mjx_khepera._src.config import SimConfig
    from mjx_khepera._src.reporting.report import _episode_words

    assert _episode_words(SimConfig(episode_s=60.0)) == "60 s episodes"
    assert _episode_words(SimConfig(episode_s=0.65)) == (
        "0.64 s episodes (20 control periods of 0.032 s: episode_s 0.65 rounded)"
    )
