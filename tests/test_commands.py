"""Every command answers as `mjx-khepera COMMAND` (mjx_khepera._src.cli), also spelled `python -m mjx_khepera COMMAND`,
and `run` as `python -m mjx_khepera.run` too; the old per-command modules are gone; importing the package changes
nothing in the process (no JAX, no hooks)."""

from __future__ import annotations

import importlib
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from mjx_khepera._src.cli import COMMANDS, main
from mjx_khepera._src.config import ConfigError

ROOT = Path(__file__).parents[1]


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_each_command_has_its_help_through_the_dispatcher(name):
    done = subprocess.run([sys.executable, "-m", "mjx_khepera", name, "--help"], capture_output=True, text=True,
                          cwd=ROOT)  # fmt: skip
    assert done.returncode == 0 and "usage:" in done.stdout, done.stderr[-500:]


def test_run_keeps_its_module_and_the_other_commands_have_none():
    run = subprocess.run([sys.executable, "-m", "mjx_khepera.run", "--help"], capture_output=True, text=True, cwd=ROOT)
    assert run.returncode == 0 and run.stdout.startswith("usage: mjx-khepera run"), run.stderr[-500:]
    gone = subprocess.run([sys.executable, "-m", "mjx_khepera.compare"], capture_output=True, text=True, cwd=ROOT)
    assert gone.returncode != 0 and "No module named mjx_khepera.compare" in gone.stderr


def test_an_unknown_command_is_exit_code_2_with_the_list(capsys):
    assert main(["dance"]) == 2
    assert "'dance' is not a command" in capsys.readouterr().err
    assert main(["runn"]) == 2
    assert "'runn' is not a command (did you mean 'run'?)" in capsys.readouterr().err


def test_the_console_script_is_the_dispatcher():
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts == {"mjx-khepera": "mjx_khepera._src.cli:console"}


def test_importing_the_package_imports_no_jax_and_only_quiets_mjx():
    code = (
        "import sys, mjx_khepera, mjx_khepera._src.cpu, pde; "
        "print('jax' in sys.modules, 'mujoco' in sys.modules, sum(type(f).__name__ == '_Quiet' for f in sys.meta_path))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert done.stdout.split() == ["False", "False", "1"], done.stderr[-500:]


def test_the_library_is_as_quiet_as_the_commands():
    code = "import mjx_khepera; mjx_khepera.make('phototaxis', sim__episode_s=0.64)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0 and done.stdout == "" and "warp" not in done.stderr, done.stdout + done.stderr


def test_the_dispatcher_lists_the_commands_and_says_its_version():
    done = subprocess.run([sys.executable, "-m", "mjx_khepera"], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0 and "python -m mjx_khepera COMMAND" in done.stdout  # the list, as --help gives it
    assert all(f"  {name} " in done.stdout for name in COMMANDS)
    done = subprocess.run([sys.executable, "-m", "mjx_khepera", "--version"], capture_output=True, text=True, cwd=ROOT)
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["dynamic"]["version"]
    assert version == {"attr": "mjx_khepera.__version__"}
    assert done.returncode == 0 and done.stdout.startswith("mjx-khepera 0.") and "jax " in done.stdout, done.stderr


@pytest.mark.parametrize("name", sorted(set(COMMANDS) - {"zdt"}))
def test_each_commands_usage_names_it_as_mjx_khepera_command(name, capsys):
    module = importlib.import_module(COMMANDS[name][0])
    with pytest.raises(SystemExit):
        module.main(["--help"])
    assert capsys.readouterr().out.startswith(f"usage: mjx-khepera {name}")


def test_a_command_speaks_in_flags_and_the_library_in_arguments(capsys):
    from mjx_khepera._src.cli.run import main as run_main
    from mjx_khepera._src.experiment.load import load_experiment

    assert run_main(["--config", "configs/smoke.yaml", "--set", "optimiser.generatoins=3"]) == 2
    assert "(did you mean 'generations'?)" in capsys.readouterr().err
    with pytest.raises(ConfigError) as error:
        load_experiment(ROOT / "configs" / "smoke.yaml", ["optimiser"])
    assert str(error.value).startswith("the override 'optimiser': expected KEY=VALUE"), error.value
    with pytest.raises(ConfigError) as error:
        load_experiment(ROOT / "configs" / "smoke.yml")
    assert f"did you mean {ROOT / 'configs' / 'smoke.yaml'}?" in str(error.value)
    assert "the configs in" in str(error.value) and "rf_localization.yaml, smoke.yaml" in str(error.value)


def test_the_citation_names_this_version_and_the_paper():
    import yaml

    import mjx_khepera

    citation = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert citation["version"] == mjx_khepera.__version__
    assert any("Autonomous Mobile Cognition" in r["title"] for r in citation["references"])
    assert f"## {mjx_khepera.__version__}" in (ROOT / "CHANGELOG.md").read_text()
