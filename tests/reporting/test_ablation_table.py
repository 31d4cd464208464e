"""The ablation's declared rule (results/ablation_notes.md) on rows of known statistics: a default departs only
where the variant is higher in every behaviour it ran in and clearly so (its interval above the base's mean) in
one; a definition of success is reported, never adopted."""

from __future__ import annotations

from mjx_khepera.reporting.ablation_table import Row, adopted_flags, decide, decisions_markdown
from mjx_khepera.reporting.results import Spread


def _row(choice: dict, mean: float, interval: tuple[float, float]) -> Row:
    rate = Spread(mean, 0.0, mean, mean, 10)
    return Row(choice, "", "paper", 10, rate, interval, 30, rate, None, {}, {}, [1], 1.0, "cpu")


SPEED, WEDGE, PARENTS = "env.robot.max_wheel_speed", "env.robot.wedge_rule", "optimiser.params.parent_selection"
LAMP, FALL_OFF = "env.sensors.light_intensity", "env.sensors.light_attenuation"
ROWS = {
    "phototaxis": [
        _row({"seed": 0}, 70.0, (60.0, 80.0)),
        _row({SPEED: 20.0}, 85.0, (78.0, 92.0)),  # higher in both, clearly here: adopted
        _row({SPEED: 5.0}, 80.0, (72.0, 88.0)),  # adopted too, but 20.0 scores higher
        _row({WEDGE: False}, 75.0, (60.0, 88.0)),  # higher in both, clearly in neither
        _row({PARENTS: "extremes"}, 85.0, (80.0, 90.0)),  # lower for RF
        _row({LAMP: 0.01}, 80.0, (72.0, 88.0)),  # only phototaxis reads the lamp: decided there, clearly higher
        _row({LAMP: 0.03, FALL_OFF: [0.0, 1.0, 0.0]}, 78.0, (65.0, 90.0)),  # higher, not clearly
    ],
    "rf_localization": [
        _row({"seed": 0}, 90.0, (85.0, 95.0)),
        _row({SPEED: 20.0}, 92.0, (88.0, 96.0)),
        _row({SPEED: 5.0}, 91.0, (85.0, 95.0)),
        _row({WEDGE: False}, 92.0, (85.0, 97.0)),
        _row({PARENTS: "extremes"}, 85.0, (80.0, 90.0)),
        _row({"env.task.success_radius": 0.1}, 95.0, (93.0, 97.0)),  # one behaviour's definition
    ],
}


def test_the_declared_rule_adopts_only_a_clear_gain_in_both_behaviours():
    verdicts = {d["choice"].get(LAMP, next(iter(d["choice"].values()))): d["verdict"] for d in decide(ROWS)}
    assert verdicts == {
        20.0: "adopt",
        5.0: "adopt (another value preferred)",
        False: "keep the default",
        "extremes": "keep the default",
        0.1: "reported only",
        0.01: "adopt",
        0.03: "keep the default",
    }
    assert adopted_flags(decide(ROWS)) == [f"--set {SPEED}=20.0", f"--set {LAMP}=0.01"]
    text = decisions_markdown(decide(ROWS))
    assert "phototaxis 85.0 [78.0, 92.0] vs 70.0" in text
    assert f"Adopted: `--set {SPEED}=20.0` `--set {LAMP}=0.01`" in text


def test_no_departure_without_a_base_row_or_when_none_is_clear():
    assert decide({"phototaxis": ROWS["phototaxis"][1:]}) == []
    only_unclear = {b: [r for r in rows if not {SPEED, LAMP} & set(r.choice)] for b, rows in ROWS.items()}
    assert adopted_flags(decide(only_unclear)) == []
    assert "Adopted: none; every default stays." in decisions_markdown(decide(only_unclear))
