"""The landscape check: the panel runs the evolution's episodes under each setting of a sweep; hand-wired seekers
find the lamp where a straight dash mostly does not; the statistics and the lamp's saturation radius are right."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from mjx_khepera._src.cli.landscape import main
from mjx_khepera._src.config import EnvConfig, SensorConfig
from mjx_khepera._src.experiment.landscape import hand_wired_ceiling, landscape, saturation_radius, spearman
from mjx_khepera._src.experiment.load import load_experiment

SHORT = ["env.sim.episode_s=30.0", "sweep=[{seed: 0}, {env.controller.wheel_drive: forward}]"]


@pytest.fixture(scope="module")
def results():
    return landscape(load_experiment("configs/phototaxis.yaml", SHORT), [], episodes=8)


def test_each_setting_scores_the_whole_panel_and_seekers_beat_the_dash(results):
    assert [r.overrides for r in results] == [{"seed": 0}, {"env.controller.wheel_drive": "forward"}]
    for r in results:
        rows = {row.controller: row for row in r.rows}
        seekers = [row for row in r.rows if row.kind == "hand-wired"]
        assert len(seekers) == 13 and {"straight dash", "wide curve"} <= set(rows)  # 10 two-unit, 3 one-unit
        best = max(s.success_rate for s in seekers)
        assert best >= 50.0 and best > rows["straight dash"].success_rate
        one_unit = [s for s in seekers if s.controller.startswith("one-unit")]
        assert len(one_unit) == 3 and max(s.success_rate for s in one_unit) > rows["straight dash"].success_rate
        assert all(0.0 <= row.fitness <= 1.0 for row in r.rows)
        assert r.saturation_radius_m == pytest.approx(0.05 / 0.2, rel=1e-6)  # the 1/d lamp at 0.05
        assert -1.0 <= r.spearman_rho <= 1.0 and isinstance(r.points_at_source, bool)


def test_the_ceiling_is_the_most_successful_hand_wired_vehicle(results):
    ceiling = hand_wired_ceiling(load_experiment("configs/phototaxis.yaml", SHORT[:1]), episodes=8)
    seekers = [row for row in results[0].rows if row.kind == "hand-wired"]
    assert ceiling.kind == "hand-wired" and ceiling.success_rate == max(s.success_rate for s in seekers)
    assert ceiling.episodes == 8


@pytest.mark.parametrize(
    "attenuation, intensity, radius",
    [((0.0, 0.0, 1.0), 0.04, math.sqrt(0.2)), ((0.0, 1.0, 0.0), 0.03, 0.15), ((1.0, 0.0, 0.0), 0.1, 0.0)],
)
def test_the_lamp_saturates_where_its_irradiance_reaches_the_tables_top(attenuation, intensity, radius):
    env = EnvConfig(sensors=SensorConfig(light_attenuation=attenuation, light_intensity=intensity))
    assert saturation_radius(env) == pytest.approx(radius, abs=1e-9)


def test_spearman_ranks_ties_by_their_mean_rank():
    assert spearman(np.array([1.0, 2.0, 3.0]), np.array([10.0, 20.0, 30.0])) == pytest.approx(1.0)
    assert spearman(np.array([1.0, 2.0, 3.0]), np.array([3.0, 2.0, 1.0])) == pytest.approx(-1.0)
    assert spearman(np.array([1.0, 2.0, 3.0, 4.0]), np.array([0.0, 0.0, 1.0, 1.0])) == pytest.approx(0.894, abs=1e-3)
    assert math.isnan(spearman(np.array([1.0, 2.0]), np.array([5.0, 5.0])))


def test_the_command_writes_the_page_and_its_json(tmp_path, capsys):
    out = tmp_path / "landscape.md"
    argv = ["configs/phototaxis.yaml", "--set", SHORT[0], "--episodes", "8", "--out", str(out)]  # the ceiling's shapes
    assert main(argv) == 0
    page, data = out.read_text(), json.loads(out.with_suffix(".json").read_text())
    assert "points at the source" in page and "light seeker" in page and data["context"]["episodes"] == 8
    assert main(["configs/phototaxis.yaml", "--episodes", "0"]) == 2
    assert "--episodes: must be at least 1" in capsys.readouterr().err
    assert main(["configs/phototaxis.yaml", "--runs", str(tmp_path)]) == 2
    assert "no genomes.npz" in capsys.readouterr().err
