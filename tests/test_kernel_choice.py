"""XLA:GPU's autotuning is off in a process that imports mjx_khepera before JAX starts a GPU, unless the user set its
level (`mjx_khepera._src.kernel_choice`: autotuning made a result depend on what the process had timed)."""

from __future__ import annotations

import os
import subprocess
import sys

from mjx_khepera._src.kernel_choice import BY_RULE, with_kernels_by_rule


def test_autotuning_is_turned_off_beside_other_flags_and_a_users_level_stands():
    assert with_kernels_by_rule("") == "--xla_gpu_autotune_level=0"
    assert with_kernels_by_rule("--xla_backend_optimization_level=0") == (
        "--xla_backend_optimization_level=0 --xla_gpu_autotune_level=0"
    )
    assert with_kernels_by_rule("--xla_gpu_autotune_level=4") == "--xla_gpu_autotune_level=4"


def test_importing_the_package_sets_the_flag_the_run_then_records():
    code = ("import os, mjx_khepera; from mjx_khepera._src.provenance import xla_flags; "
            "print(os.environ['XLA_FLAGS']); print(xla_flags())")  # fmt: skip
    env = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}
    lines = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert lines.stdout.split("\n")[:2] == [BY_RULE, BY_RULE]
    env["XLA_FLAGS"] = "--xla_gpu_autotune_level=2"
    lines = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert lines.stdout.split("\n")[:2] == ["--xla_gpu_autotune_level=2"] * 2
