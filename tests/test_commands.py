"""Every command answers under both its names: `mjx-khepera COMMAND` (mjx_khepera.cli) and the old
`python -m mjx_khepera.COMMAND`; importing the package changes nothing in the process (no JAX, no hooks)."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from mjx_khepera.cli import COMMANDS, main

ROOT = Path(__file__).parents[1]
OLD_FORMS = {name: f"mjx_khepera.{name}" for name in COMMANDS} | {
    "levers": "mjx_khepera.bench.levers",
    "zdt": "pde.benchmarks",
}


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_each_command_has_its_help_under_both_names(name):
    for module in (OLD_FORMS[name], f"mjx_khepera.cli {name}"):
        done = subprocess.run(
            [sys.executable, "-m", *module.split(), "--help"], capture_output=True, text=True, cwd=ROOT
        )
        assert done.returncode == 0 and "usage:" in done.stdout, (module, done.stderr[-500:])


def test_an_unknown_command_is_exit_code_2_with_the_list(capsys):
    assert main(["dance"]) == 2
    assert "'dance' is not a command" in capsys.readouterr().err


def test_the_console_script_is_the_dispatcher():
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts == {"mjx-khepera": "mjx_khepera.cli:console"}


def test_importing_the_package_imports_no_jax_and_installs_no_hook():
    code = (
        "import sys, mjx_khepera, mjx_khepera.cpu, pde; "
        "print('jax' in sys.modules, any(type(f).__name__ == '_Quiet' for f in sys.meta_path))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert done.stdout.split() == ["False", "False"], done.stderr[-500:]
