"""mjx-khepera sanity: its JSON says whether it passed and the bound it held the penetration to, and it
names its phases as it goes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mjx_khepera._src.cli.sanity import main

SMOKE = str(Path(__file__).parents[2] / "configs" / "smoke.yaml")


@pytest.mark.slow
def test_sanity_reports_passed_and_its_bound(tmp_path, capsys):
    out = tmp_path / "sanity.json"
    code = main(["--config", SMOKE, "--episodes", "4", "--episode-s", "0.256", "--out", str(out)])
    captured = capsys.readouterr()
    result = json.loads(out.read_text())
    assert result == json.loads(captured.out)
    bound = result["penetration_bound_m"]
    assert result["passed"] is (code == 0) and bound == pytest.approx(2 * 10 * 0.008 * 0.032 * 1.1)  # two steps
    assert result["passed"] == (result["diverged"] == 0 and result["max_penetration_m"] < bound)
    assert "random-genome episodes" in captured.err and "checked in" in captured.err


def test_sanity_bad_seed_is_one_line(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--seed", "-1"])
    assert stop.value.code == 2 and "--seed: must be in [0, 2147483646]" in capsys.readouterr().err
