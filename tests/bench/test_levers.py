"""The levers benchmark's dry run: the baseline in this process and the command-buffer variant in a child process
under its own XLA_FLAGS, both timed, compared bit for bit, and named in the JSON."""

from __future__ import annotations

import json

import pytest

from mjx_khepera._src.cli.levers import main, variants


def test_the_baseline_then_r_and_k_come_first():
    assert variants([1, 2], [1, 10], [1, 4]) == [
        (1, 1, 1), (1, 1, 4), (1, 10, 1), (1, 10, 4), (2, 1, 1), (2, 10, 1)
    ]  # fmt: skip


@pytest.mark.slow
def test_quick_run_names_device_settings_and_the_child_variant(tmp_path, capsys):
    out = tmp_path / "levers.json"
    # The refill rounds' lever is checked bit for bit in tests/evolution/test_acceptance.py; here one round a rollout.
    argv = ["--quick", "--out", str(out), "--unrolls", "1", "--ks", "1", "--rounds", "1", "--generations", "1"]
    assert main(argv) == 0
    result = json.loads(out.read_text())
    assert result["device"].startswith("cpu") and "configs/smoke.yaml" in result["config"]
    rows = result["variants"]
    assert [(r["flags"], r["unroll"], r["generations_per_call"], r["refill_rounds_per_call"]) for r in rows] == [
        ("default", 1, 1, 1),
        ("cb_loops", 1, 1, 1),
    ]
    assert "--xla_gpu_enable_command_buffer=" in rows[1]["xla_flags"]
    for row in rows:
        assert row["generation_s"] > 0 and row["first_call_s"] >= row["compile_s"] >= 0
        assert row["bitwise_equal_to_baseline"] and row["compared_generations"] == 3
        assert "1 repeats x 6 members x 1 episodes x 1.28 s" in row["batch"]
    assert "cb_loops u1 k1 r1:" in capsys.readouterr().out


def test_an_existing_out_is_replaced_only_when_asked(tmp_path, capsys):
    out = tmp_path / "levers.json"
    out.write_text("{}")
    with pytest.raises(SystemExit) as caught:
        main(["--quick", "--out", str(out)])
    assert caught.value.code == 2 and "give --overwrite" in capsys.readouterr().err
    assert out.read_text() == "{}"
