"""The ablation's declared rule (results/ablation/notes.md) on rows of known statistics: a default departs only
where the variant is higher in every behaviour it ran in and clearly so (its interval above the base's mean) in
one; a definition of success is reported, never adopted."""

from __future__ import annotations

import dataclasses

from mjx_khepera._src.reporting.ablation_table import (
    Row,
    adopted_flags,
    decide,
    decisions_markdown,
    markdown,
    paired_difference,
)
from mjx_khepera._src.reporting.results import Spread


def _row(choice: dict, mean: float, interval: tuple[float, float]) -> Row:
    rate = Spread(mean, 0.0, mean, mean, 10)
    return Row(choice, "", "paper", 10, rate, interval, 30, rate, None, {}, {}, [1], 1.0, "cpu")


def pair(choice: dict, rates: tuple[float, ...]) -> Row:
    """A row whose repeats scored `rates` (so a paired difference can be taken)."""
    return dataclasses.replace(_row(choice, sum(rates) / len(rates), (0.0, 100.0)), run_rates=rates)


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
    verdicts = {d.choice.get(LAMP, next(iter(d.choice.values()))): d.verdict for d in decide(ROWS)}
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


DRIVE = "env.controller.wheel_drive"
BOTH = {
    "phototaxis": [
        _row({"seed": 0}, 70.0, (60.0, 80.0)),
        _row({DRIVE: "forward"}, 80.0, (72.0, 88.0)),
        _row({LAMP: 0.01}, 82.0, (75.0, 90.0)),
    ],
    "rf_localization": [_row({"seed": 0}, 90.0, (85.0, 95.0)), _row({DRIVE: "forward"}, 95.0, (92.0, 98.0))],
}


def _with_combined(mean: float) -> dict:
    return {**BOTH, "phototaxis": [*BOTH["phototaxis"], _row({DRIVE: "forward", LAMP: 0.01}, mean, (70.0, 95.0))]}


def test_a_combination_of_two_passing_changes_keeps_both_only_if_it_matches_the_better():
    verdicts = {json_key(d.choice): d.verdict for d in decide(_with_combined(82.0))}
    assert verdicts == {DRIVE: "adopt", LAMP: "adopt", f"{DRIVE}+{LAMP}": "adopt together"}
    assert adopted_flags(decide(_with_combined(82.0))) == [f'--set {DRIVE}="forward"', f"--set {LAMP}=0.01"]
    # below the better single (the lamp, 82.0): only the lamp stays
    verdicts = {json_key(d.choice): d.verdict for d in decide(_with_combined(81.0))}
    assert verdicts[f"{DRIVE}+{LAMP}"] == "keep apart (below the better single change)"
    assert verdicts[DRIVE] == "not adopted (the combination fell short)"
    assert adopted_flags(decide(_with_combined(81.0))) == [f"--set {LAMP}=0.01"]


def test_a_combination_of_changes_that_did_not_both_pass_is_reported_only():
    rows = _with_combined(90.0)
    rows["rf_localization"] = [rows["rf_localization"][0], _row({DRIVE: "forward"}, 85.0, (80.0, 90.0))]
    verdicts = {json_key(d.choice): d.verdict for d in decide(rows)}
    assert verdicts == {DRIVE: "keep the default", LAMP: "adopt",
                        f"{DRIVE}+{LAMP}": "reported only (its changes did not all pass)"}  # fmt: skip
    assert adopted_flags(decide(rows)) == [f"--set {LAMP}=0.01"]


def test_a_combination_holding_a_change_that_failed_is_reported_only_even_beside_two_that_passed():
    """Three changes, two of which pass (the lamp, acceptance) and one not (the drive, lower in RF): the triple is
    not adopted, whatever it scores; the pair of the two that passed may be."""
    accept = "optimiser.params.acceptance"
    rows = {
        "phototaxis": [
            _row({"seed": 0}, 70.0, (60.0, 80.0)),
            _row({DRIVE: "forward"}, 72.0, (62.0, 82.0)),
            _row({LAMP: 0.01}, 80.0, (72.0, 88.0)),
            _row({accept: "dominates"}, 82.0, (75.0, 90.0)),
            _row({LAMP: 0.01, accept: "dominates"}, 88.0, (82.0, 93.0)),
            _row({DRIVE: "forward", LAMP: 0.01, accept: "dominates"}, 93.0, (89.0, 96.0)),
        ],
        "rf_localization": [
            _row({"seed": 0}, 90.0, (85.0, 95.0)),
            _row({DRIVE: "forward"}, 88.0, (84.0, 92.0)),
            _row({accept: "dominates"}, 99.0, (98.0, 100.0)),
        ],
    }
    verdicts = {json_key(d.choice): d.verdict for d in decide(rows)}
    assert verdicts[f"{LAMP}+{accept}"] == "adopt together"
    assert verdicts[f"{DRIVE}+{LAMP}+{accept}"] == "reported only (its changes did not all pass)"
    assert adopted_flags(decide(rows)) == [f"--set {LAMP}=0.01", f'--set {accept}="dominates"']


def json_key(choice: dict) -> str:
    return "+".join(sorted(choice))


def test_the_paired_difference_is_taken_repeat_by_repeat_and_reported_beside_the_rule():
    base = dataclasses.replace(_row({"seed": 0}, 50.0, (40.0, 60.0)), run_rates=(40.0, 50.0, 60.0))
    variant = dataclasses.replace(_row({DRIVE: "forward"}, 60.0, (45.0, 75.0)), run_rates=(50.0, 60.0, 70.0))
    mean, (low, high) = paired_difference(variant, base)
    assert (mean, low, high) == (10.0, 10.0, 10.0)  # every repeat gains 10 points: no spread in the difference
    assert paired_difference(variant, dataclasses.replace(base, run_rates=(40.0, 50.0))) is None
    text = decisions_markdown(decide({"phototaxis": [base, variant]}))
    assert "phototaxis +10.0 [+10.0, +10.0]" in text


def test_a_change_both_behaviours_read_waits_for_its_second_row():
    wheels = "env.robot.wheel_radius"
    rows = {**ROWS, "phototaxis": [*ROWS["phototaxis"], _row({wheels: 0.0075}, 95.0, (90.0, 99.0))]}
    verdict = next(d.verdict for d in decide(rows) if wheels in d.choice)
    assert verdict == "undecided (its rf_localization row has not run)"  # clear in phototaxis, yet not adopted
    assert f"--set {wheels}=0.0075" not in adopted_flags(decide(rows))
    alone = {"phototaxis": [ROWS["phototaxis"][0], _row({wheels: 0.0075}, 95.0, (90.0, 99.0))]}
    assert adopted_flags(decide(alone)) == [f"--set {wheels}=0.0075"]  # an ablation of one behaviour decides on it


def test_a_change_to_one_behaviours_own_world_is_decided_on_its_rows_alone():
    """Where phototaxis' lamp stands is phototaxis' own (RF's config places its emitter itself)."""
    lamp = {"env.arena.source": ["TR"], "evaluation.start_positions": ["TL", "BL", "BR", "CO"]}
    rows = {**ROWS, "phototaxis": [*ROWS["phototaxis"], _row(lamp, 95.0, (90.0, 99.0))]}
    assert next(d.verdict for d in decide(rows) if d.choice == lamp) == "adopt"
    wheels = {**lamp, "env.robot.wheel_radius": 0.0075}  # with a setting both read, it waits for RF's row again
    rows = {**ROWS, "phototaxis": [*ROWS["phototaxis"], _row(wheels, 95.0, (90.0, 99.0))]}
    assert next(d.verdict for d in decide(rows) if d.choice == wheels).startswith("undecided")


def test_a_departure_from_the_papers_algorithm_is_reported_never_adopted():
    floor = {"optimiser.params.min_parents": 15}
    rows = {"phototaxis": [ROWS["phototaxis"][0], _row(floor, 99.0, (97.0, 100.0))]}
    decisions = decide(rows)
    assert decisions[0].verdict.startswith("reported only") and adopted_flags(decisions) == []


def test_a_setting_newer_than_the_base_counts_as_a_change_only_away_from_its_default():
    from mjx_khepera._src.reporting.ablation_table import config_difference

    old = {"optimiser": {"params": {"crossover_rate": 0.7}}}
    assert config_difference({"optimiser": {"params": {"crossover_rate": 0.7, "min_parents": 3}}}, old) == {}
    assert config_difference({"optimiser": {"params": {"crossover_rate": 0.7, "min_parents": 15}}}, old) == {
        "optimiser.params.min_parents": 15
    }


def test_the_first_folder_of_a_behaviour_is_its_base_sweep_or_not():
    """Two single runs (committed): the first is the base, the second's one change is read against it."""
    from pathlib import Path

    from mjx_khepera._src.reporting.ablation_table import rows_of

    results, references = Path(__file__).parents[2] / "results" / "ablation", {}
    base = rows_of(results / "phototaxis_control_32ms", references)
    forward = rows_of(results / "phototaxis_forward_32ms", references)
    assert [r.choice for r in base] == [{}]
    assert [r.choice for r in forward] == [{"env.controller.wheel_drive": "forward"}]


def test_a_change_of_code_alone_is_kept_only_where_no_behaviour_moved():
    """Same config, other code (a faster form of the step, say): its rule asks whether the results moved (each
    paired interval contains 0), not whether they improved; it needs every behaviour's row, and sets no flag."""
    from mjx_khepera._src.reporting.ablation_table import MODEL_CODE

    code = {MODEL_CODE: "7aeedae6f6f3"}
    bases = {b: pair({"seed": 0}, (40.0, 50.0, 60.0, 70.0)) for b in ("phototaxis", "rf_localization")}
    same = {b: [bases[b], pair(code, (40.0, 50.0, 60.0, 70.0))] for b in bases}
    (decision,) = decide(same)
    assert decision.verdict.startswith("keep the new code") and decision.flags == [] and adopted_flags([decision]) == []
    assert "model code 7aeedae6f6f3" in decisions_markdown([decision])
    moved = {**same, "rf_localization": [bases["rf_localization"], pair(code, (50.0, 60.0, 70.0, 80.0))]}
    assert decide(moved)[0].verdict.startswith("restore the base's code")  # +10 in every repeat
    alone = {**same, "rf_localization": [bases["rf_localization"]]}
    assert decide(alone)[0].verdict == "undecided (its rf_localization row has not run)"


def test_a_run_of_the_bases_config_under_other_code_is_read_as_a_change_of_code(tmp_path):
    import json
    from pathlib import Path

    from mjx_khepera._src.reporting.ablation_table import MODEL_CODE, rows_of

    committed = Path(__file__).parents[2] / "results" / "ablation" / "phototaxis_rounds4" / "summary.json"
    summary = json.loads(committed.read_text(encoding="utf-8"))
    for name, code in (("base", summary["provenance"]["model_code"]), ("other", "0123456789ab")):
        (tmp_path / name).mkdir()
        summary["provenance"]["model_code"] = code
        (tmp_path / name / "summary.json").write_text(json.dumps(summary), encoding="utf-8")
    references = {}
    assert [r.choice for r in rows_of(tmp_path / "base", references)] == [{}]
    assert [r.choice for r in rows_of(tmp_path / "other", references)] == [{MODEL_CODE: "0123456789ab"}]
    assert [r.choice for r in rows_of(tmp_path / "base", references)] == [{}]  # the base's own code: no change


def test_a_run_of_the_bases_config_under_other_xla_flags_is_read_as_a_change_of_how_it_was_computed(tmp_path):
    """A summary that predates the record of XLA flags ran under none; a run under --xla_gpu_autotune_level=0 (its
    kernels chosen by rule, not by timing) is its own row, decided as a change of code is: did the results move?"""
    import json
    from pathlib import Path

    from mjx_khepera._src.reporting.ablation_table import MODEL_CODE, XLA_FLAGS, rows_of

    committed = Path(__file__).parents[2] / "results" / "ablation" / "phototaxis_rounds4" / "summary.json"
    summary = json.loads(committed.read_text(encoding="utf-8"))
    assert "xla_flags" not in summary["provenance"]  # written before the flags were recorded
    base_code = summary["provenance"]["model_code"]
    (tmp_path / "base").mkdir()
    (tmp_path / "base" / "summary.json").write_text(json.dumps(summary), encoding="utf-8")
    off = "--xla_gpu_autotune_level=0"
    for name, code, flags in (("flags", base_code, off), ("both", "0123456789ab", off), ("none", base_code, "")):
        (tmp_path / name).mkdir()
        summary["provenance"].update(model_code=code, xla_flags=flags)
        (tmp_path / name / "summary.json").write_text(json.dumps(summary), encoding="utf-8")
    references = {}
    assert [r.choice for r in rows_of(tmp_path / "base", references)] == [{}]
    (flagged,) = rows_of(tmp_path / "flags", references)
    assert flagged.choice == {XLA_FLAGS: "--xla_gpu_autotune_level=0"}
    assert [r.choice for r in rows_of(tmp_path / "both", references)] == [
        {MODEL_CODE: "0123456789ab", XLA_FLAGS: "--xla_gpu_autotune_level=0"}
    ]
    assert [r.choice for r in rows_of(tmp_path / "none", references)] == [{}]  # none recorded is none
    table = markdown("phototaxis", [flagged])
    assert "XLA flags `--xla_gpu_autotune_level=0`" in table


def test_a_change_of_xla_flags_is_decided_by_whether_the_results_moved():
    from mjx_khepera._src.reporting.ablation_table import XLA_FLAGS

    flags = {XLA_FLAGS: "--xla_gpu_autotune_level=0"}
    bases = {b: pair({"seed": 0}, (40.0, 50.0, 60.0, 70.0)) for b in ("phototaxis", "rf_localization")}
    same = {b: [bases[b], pair(flags, (50.0, 40.0, 70.0, 60.0))] for b in bases}
    (decision,) = decide(same)
    assert decision.verdict.startswith("keep the new XLA flags") and decision.flags == []
    text = decisions_markdown([decision])
    assert "Adopted: none" in text and "Kept, as the same model computed another way: XLA flags" in text
    moved = {**same, "phototaxis": [bases["phototaxis"], pair(flags, (30.0, 40.0, 50.0, 60.0))]}
    assert decide(moved)[0].verdict.startswith("restore the base's XLA flags")  # -10 in every repeat
