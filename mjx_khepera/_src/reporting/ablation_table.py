"""mjx-khepera ablation: the model choices side by side, from experiment folders (results/ablation/earlier.md).

Each folder is one `python -m mjx_khepera.run` output: a sweep (one compiled program, one row per variant: the
choice it changes and its value) or a single run (one row: the settings in which its config differs from the
first sweep's of the same behaviour, e.g. a wall model, which changes the compiled program). Per row: test
success over the repeats with a 95 % interval (percentile bootstrap over the repeats, which resamples whole runs,
since a run's episodes are not independent), the success of the other tested set (front or population), the
robustness averages, the global front's hidden units and the evolution's time.

`decide` applies the rule declared before the runs (results/ablation/notes.md) to those rows: a setting departs from
its default only if its variant's mean success is higher than the base's in every behaviour it was run in (both, for
a setting both read; phototaxis alone for its lamp) and its 95 % interval lies above the base's mean in at least
one. A change that both read stays undecided while one of its two rows is missing. What counts as success (the
success radius, the stay) is a definition, not a model choice: its rows are reported, never adopted. A row that
combines two changes that each passed keeps both only if it does at least as well as the better of them (the notes'
addendum). A run whose config is the base's but whose code or XLA flags are not (`provenance.model_code`,
`provenance.xla_flags`: the same model computed another way, a faster form of the step, or kernels chosen by rule
instead of by timing) is a row of its own, `COMPUTED`, decided by another rule: the new way stays only if, in every
behaviour the change reaches, the paired difference's 95 % interval contains 0.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from mjx_khepera._src.config import to_dict
from mjx_khepera._src.files import clean, write_table
from mjx_khepera._src.reporting.result_files import read_summary
from mjx_khepera._src.reporting.results import Spread, Summary
from mjx_khepera._src.reporting.tables import (
    bootstrap_interval,
    front_hidden_units,
    left_out_note,
    markdown_table,
    spread,
)

FAMILIES = ("start_positions", "obstacles", "moving_source")
DEFINITIONS = ("env.task.success_radius", "evaluation.stay_s")  # what counts as success: reported, never adopted
DIAGNOSTICS = ("optimiser.params.min_parents",)  # departures from the paper's algorithm: reported, never adopted
# Settings newer than some committed runs, with their defaults: a config that predates one ran at its default.
ADDED_LATER = {"optimiser.params.min_parents": 3}
# The settings only one behaviour reads (tasks/phototaxis.py, tasks/rf_localization.py: its inputs and its score);
# both read every other setting, so the rule judges a change to one of those on both behaviours' rows.
READ_BY_ONE = {"env.sensors.light_": "phototaxis", "env.sensors.rf_range": "rf_localization",
               "env.sensors.signal_": "rf_localization"}  # fmt: skip
# Settings each behaviour's config sets for its own world (where its source stands, which named starts it tests):
# a change to them is that behaviour's alone, judged on the rows that make it.
OWN_WORLD = ("env.arena.source", "evaluation.start_positions")
# A run that differs from its base only in how it was computed: its choice is {MODEL_CODE: the code's fingerprint}
# and/or {XLA_FLAGS: the flags}, where each differs. A summary written before its flags were recorded ran without
# any: the project set none until it turned XLA:GPU's autotuning off (kernel_choice).
MODEL_CODE = "model_code"
XLA_FLAGS = "xla_flags"
COMPUTED = (MODEL_CODE, XLA_FLAGS)


def readers(choice: dict, behaviours) -> set[str]:
    """The behaviours (of `behaviours`, those the ablation holds) that read every setting `choice` changes (none
    where it changes only a behaviour's own world, `OWN_WORLD`: the rows that change it are all it needs)."""
    shared = [key for key in choice if not key.startswith(OWN_WORLD)]
    read = set(behaviours) if shared else set()
    for key in shared:
        read &= {one for prefix, one in READ_BY_ONE.items() if key.startswith(prefix)} or read
    return read


def _flat(data: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in data.items():
        path = f"{prefix}{key}"
        out |= _flat(value, path + ".") if isinstance(value, dict) else {path: value}
    return out


def config_difference(config: dict, reference: dict) -> dict:
    """The leaf settings of `config` that differ from `reference` (names, seeds, sweeps and the validity checks,
    which judge a run but never change it, left out)."""
    ignore = ("name", "seed", "sweep", "devices", "validity")
    a, b = _flat(config), _flat(reference)
    return {k: v for k, v in a.items() if not k.startswith(ignore) and b.get(k, ADDED_LATER.get(k)) != v}


@dataclasses.dataclass(frozen=True)
class Row:
    """One variant's line of the ablation (ablation JSON holds these fields in this order)."""

    choice: Mapping[str, Any]  # the settings it changes from the base
    source: str  # its folder
    tested: str  # the headline reading
    repeats: int
    success_rate: Spread
    success_interval_95: tuple[float, float] | None
    episodes: int
    time_taken_s: Spread
    stayed_rate: float | None
    readings_success: Mapping[str, float | None]
    robustness_success: Mapping[str, float | None]
    global_front_hidden: list[int]
    evolution_s: float
    device: str
    run_rates: tuple[float, ...] = ()  # each repeat's success, in seed order (paired with the base's)


def row(summary: Summary, runs: list[int], choice: dict, source: str) -> Row:
    """One variant's statistics over its repeats `runs` (indices into summary.json's run lists)."""
    readings, reading = summary.readings, summary.reading
    tests = [readings[reading].trials[r] for r in runs]
    rates = [t.rate.success_rate for t in tests]
    by_run = [readings[reading].robustness_by_run[r] for r in runs]
    return Row(
        choice=choice,
        source=source,
        tested=reading,
        repeats=len(runs),
        success_rate=spread(rates),
        success_interval_95=bootstrap_interval(rates),
        episodes=sum(t.rate.episodes for t in tests),
        time_taken_s=spread([t.rate.time_taken_s for t in tests]),
        stayed_rate=spread([t.rate.stayed_rate for t in tests]).mean,
        readings_success={
            name: spread([r.trials[i].rate.success_rate for i in runs]).mean for name, r in readings.items()
        },
        robustness_success={
            f: spread([v.success_rate for run in by_run for v in run.get(f, {}).values()]).mean
            for f in FAMILIES
            if any(f in run for run in by_run)
        },
        global_front_hidden=front_hidden_units([summary.evolution.runs[r].front for r in runs]),
        evolution_s=summary.timing.evolution_s,
        device=summary.timing.device,
        run_rates=tuple(rates),
    )


def rows_of(folder: Path, references: dict) -> list[Row]:
    """The rows of one experiment folder; `references` maps a behaviour to the config of its first folder, the base
    every later folder's one change is read against (a sweep's variants carry their own changes)."""
    summary = read_summary(folder / "summary.json")
    config, repeats = clean(to_dict(summary.config)), summary.config.optimiser.repeats  # leaf by leaf, as data
    made = summary.provenance
    code, flags = (made.model_code, made.xla_flags or "") if made else (None, "")
    reference, base_code, base_flags = references.setdefault(summary.behaviour, (config, code, flags))
    if summary.sweep:
        return [row(summary, list(v.runs), dict(v.overrides), str(folder)) for v in summary.sweep]
    choice = config_difference(config, reference)
    if not choice:
        if None not in (code, base_code) and code != base_code:
            choice[MODEL_CODE] = code
        if flags != base_flags:
            choice[XLA_FLAGS] = flags
    return [row(summary, list(range(repeats)), choice, str(folder))]


def _label(choice: dict) -> str:
    """The changed settings; a seed only where it is not 0 (the repeats of a seed study)."""
    if any(k in choice for k in COMPUTED):
        code = [f"model code {choice[MODEL_CODE]}"] if MODEL_CODE in choice else []
        flags = [f"XLA flags `{choice[XLA_FLAGS] or '(none)'}`"] if XLA_FLAGS in choice else []
        return ", ".join(code + flags)
    shown = {k: v for k, v in choice.items() if k != "seed" or v != 0}
    return ", ".join(f"`{k.split('.', 1)[-1]}` = {json.dumps(v)}" for k, v in shown.items()) or "**base**"


def _pct(value) -> str:
    return "—" if value is None else f"{value:.1f}"


def markdown(behaviour: str, rows: list[Row]) -> str:
    header = [
        "choice (one change from the base)",
        "test success % (mean over repeats)",
        "95 % interval",
        "time taken s",
        "front / paper / population %",
        "stayed >= stay_s %",
        "robustness % (start / obstacles / moving)",
        "global front hidden units",
        "evolution s",
    ]
    table = []
    for r in rows:
        ci = r.success_interval_95
        rob = " / ".join(_pct(r.robustness_success.get(f)) for f in FAMILIES)
        readings = " / ".join(_pct(r.readings_success.get(n)) for n in ("front", "paper", "population"))
        table.append(
            [
                _label(r.choice),
                _pct(r.success_rate.mean),
                "—" if ci is None else f"[{ci[0]:.1f}, {ci[1]:.1f}]",
                _pct(r.time_taken_s.mean),
                readings,
                _pct(r.stayed_rate),
                rob,
                ", ".join(map(str, r.global_front_hidden)),
                f"{r.evolution_s:.1f}",
            ]
        )
    tested = rows[0].tested if rows else ""
    return f"## {behaviour} (headline reading: {tested}; selection seeds)\n\n" + markdown_table(header, table) + "\n"


def _changed(choice: dict) -> str:
    """A row's choice without its seed (the base of a sweep is `{seed: 0}`), as a key."""
    return json.dumps({k: v for k, v in choice.items() if k != "seed"}, sort_keys=True)


def paired_difference(variant: Row, base: Row) -> tuple[float, tuple[float, float]] | None:
    """The mean of the repeats' differences (variant - base, repeat by repeat: the same seeds and initial
    populations) with its 95 % bootstrap interval; None unless both rows hold the same number of repeats.
    Reported beside the rule, which it does not enter."""
    a, b = variant.run_rates, base.run_rates
    if not a or len(a) != len(b) or None in (*a, *b):
        return None
    differences = [x - y for x, y in zip(a, b)]
    return float(np.mean(differences)), bootstrap_interval(differences)


@dataclasses.dataclass(frozen=True)
class BehaviourVerdict:
    """A variant's figures in one behaviour, beside the base's (the ablation JSON's `behaviours` entries)."""

    mean: float | None
    interval_95: tuple[float, float] | None
    base_mean: float | None
    paired_difference: tuple[float, tuple[float, float]] | None


@dataclasses.dataclass(frozen=True)
class Decision:
    """The declared rule on one variant (the ablation JSON's `decisions`, fields in this order)."""

    choice: Mapping[str, Any]
    behaviours: Mapping[str, BehaviourVerdict]
    verdict: str
    score: float | None  # the summed means, which ranks two adopted values of one setting
    flags: list[str]


def _same_results(pairs: list[tuple[float, tuple[float, float]] | None], choice: dict) -> str:
    """The rule for a change of how the model is computed (`COMPUTED`), on its paired differences, one a
    behaviour."""
    what = " and ".join(w for k, w in ((MODEL_CODE, "code"), (XLA_FLAGS, "XLA flags")) if k in choice)
    if None in pairs or None in (p[1] for p in pairs):
        return f"undecided (the change of {what} needs paired repeats)"
    if all(low <= 0.0 <= high for _, (low, high) in pairs):
        return f"keep the new {what} (no difference the repeats can see)"
    return f"restore the base's {what} (the results moved)"


def _decision(choice: dict, by: dict[str, Row], base: dict[str, Row]) -> Decision:
    """One variant (its rows by behaviour) against the base rows, by the declared rule. A change that a behaviour
    of the ablation reads but has no row for waits for it: its verdict is never "adopt" on the others alone."""
    mean = {b: r.success_rate.mean for b, r in by.items()}
    base_mean = {b: base[b].success_rate.mean for b in by}
    low = {b: (r.success_interval_95 or (None, None))[0] for b, r in by.items()}
    comparable = None not in (*mean.values(), *base_mean.values())
    higher = comparable and all(mean[b] > base_mean[b] for b in by)
    clear = comparable and any(low[b] is not None and low[b] > base_mean[b] for b in by)
    definition = any(key.startswith(DEFINITIONS) for key in choice)
    diagnostic = any(key.startswith(DIAGNOSTICS) for key in choice)
    missing = sorted(readers(choice, base) - set(by))
    pairs = {b: paired_difference(by[b], base[b]) for b in by}
    if definition:
        verdict = "reported only"
    elif diagnostic:
        verdict = "reported only (a diagnostic: not the paper's algorithm)"
    elif missing:
        verdict = f"undecided (its {' and '.join(missing)} row has not run)"
    elif any(k in choice for k in COMPUTED):
        verdict = _same_results(list(pairs.values()), choice)
    else:
        verdict = "adopt" if higher and clear else "keep the default"
    return Decision(
        choice=choice,
        behaviours={b: BehaviourVerdict(mean[b], by[b].success_interval_95, base_mean[b], pairs[b]) for b in by},
        verdict=verdict,
        score=sum(mean.values()) if comparable else None,
        flags=[f"--set {k}={json.dumps(v)}" for k, v in choice.items() if k not in COMPUTED],
    )


def _parts(i: int, decisions: list[Decision]) -> list[int]:
    """The other variants whose changes together make up decision i's: two or more of them, or none."""
    choice = decisions[i].choice
    parts = [j for j, d in enumerate(decisions) if d.choice != choice and d.choice.items() <= choice.items()]
    covered = {k for j in parts for k in decisions[j].choice}
    return parts if len(parts) >= 2 and covered == set(choice) else []


def _combine(i: int, parts: list[int], decisions: list[Decision], verdicts: list[str]) -> None:
    """The addendum's rule (results/ablation/notes.md) on decision i, the combination of `parts`, in `verdicts`:
    two changes that each passed are adopted together only if their combination's mean is at least the better
    one's in every behaviour the combination ran in; otherwise only the single change with the higher mean stays
    adopted."""
    adopted = [j for j in parts if verdicts[j] == "adopt"]
    if len(adopted) < 2 or {k for j in adopted for k in decisions[j].choice} != set(decisions[i].choice):
        verdicts[i] = "reported only (its changes did not all pass)"
        return
    ran = decisions[i].behaviours
    mean = lambda j, b: decisions[j].behaviours[b].mean  # noqa: E731
    best = max(adopted, key=lambda j: sum(mean(j, b) for b in ran))
    together = all(v.mean >= max(mean(j, b) for j in adopted) for b, v in ran.items())
    verdicts[i] = "adopt together" if together else "keep apart (below the better single change)"
    for j in adopted:
        if not together and j != best:
            verdicts[j] = "not adopted (the combination fell short)"


def decide(by_behaviour: dict[str, list[Row]]) -> list[Decision]:
    """The declared rule on every variant: {choice, by behaviour (mean, interval, base mean), verdict, flags};
    verdict "adopt", "keep the default" or "reported only". Of two adopted values of one setting, the one with the
    higher summed mean keeps "adopt" (the other says "adopt (another value preferred)"). A variant that combines two
    or more others is decided by the addendum's rule (`_combine`)."""
    base = {b: next((r for r in rows if _changed(r.choice) == "{}"), None) for b, rows in by_behaviour.items()}
    if None in base.values():  # a behaviour without its base row: nothing to decide against
        return []
    variants: dict[str, dict[str, Row]] = {}
    for b, rows in by_behaviour.items():
        for r in rows:
            if _changed(r.choice) != "{}":
                variants.setdefault(_changed(r.choice), {})[b] = r
    decisions = [_decision(json.loads(key), by, base) for key, by in variants.items()]
    parts = [_parts(i, decisions) for i in range(len(decisions))]
    verdicts = [d.verdict for d in decisions]  # what the two rules below revise, in turn
    singles = [i for i, p in enumerate(parts) if not p]
    for i in singles:  # one value per setting: the best-scoring adopted one
        choice = set(decisions[i].choice)
        rivals = [j for j in singles if verdicts[j] == "adopt" and set(decisions[j].choice) & choice]
        if verdicts[i] == "adopt" and max(rivals, key=lambda j: decisions[j].score) != i:
            verdicts[i] = "adopt (another value preferred)"
    for i, p in enumerate(parts):
        if p:
            _combine(i, p, decisions, verdicts)
    return [dataclasses.replace(d, verdict=v) for d, v in zip(decisions, verdicts)]


def adopted_flags(decisions: list[Decision]) -> list[str]:
    """The `--set` flags of the adopted departures (empty when every default stays)."""
    return [f for d in decisions if d.verdict == "adopt" for f in d.flags]


def decisions_markdown(decisions: list[Decision]) -> str:
    lines = ["## Decisions (the declared rule)", ""]
    rows = []
    for d in decisions:
        shown, paired = [], []
        for b, v in d.behaviours.items():
            ci = v.interval_95
            interval = "—" if ci is None else f"[{ci[0]:.1f}, {ci[1]:.1f}]"
            shown.append(f"{b} {_pct(v.mean)} {interval} vs {_pct(v.base_mean)}")
            pair = v.paired_difference
            paired.append(f"{b} {pair[0]:+.1f} [{pair[1][0]:+.1f}, {pair[1][1]:+.1f}]" if pair else f"{b} —")
        rows.append([_label(d.choice), "; ".join(shown), "; ".join(paired), d.verdict])
    header = ["choice", "success % [95 % interval] vs the base's mean", "paired difference (points) [95 %]", "verdict"]
    lines.append(markdown_table(header, rows))
    lines += ["", "The paired difference (each repeat against the base's repeat of the same seed) is reported beside "
              "the rule, which it does not enter, but for a row of other code, which it decides."]  # fmt: skip
    flags = adopted_flags(decisions)
    lines += ["", "Adopted: " + (" ".join(f"`{f}`" for f in flags) if flags else "none; every default stays.")]
    kept = [_label(d.choice) for d in decisions if d.verdict.startswith("keep the new")]
    if kept:
        lines += ["", f"Kept, as the same model computed another way: {'; '.join(kept)}."]
    return "\n".join(lines) + "\n"


def ablate(runs: list[str], out: str, notes: str | None = None, left_out: dict[str, str] | None = None) -> int:
    """The ablation tables of the experiment folders `runs`, written to `out` (Markdown) and its JSON; `left_out`
    (folder -> why) names the invalid runs left out."""
    missing = [f for f in runs if not (Path(f) / "summary.json").is_file()]
    if missing:
        print(f"error: no summary.json in {missing}", file=sys.stderr)
        return 2
    references, by_behaviour = {}, {}
    for folder in runs:
        folder_rows = rows_of(Path(folder), references)
        by_behaviour.setdefault(read_summary(Path(folder) / "summary.json").behaviour, []).extend(folder_rows)
    text = "\n".join(markdown(b, rows) for b, rows in by_behaviour.items())
    decisions = decide(by_behaviour)
    if decisions:
        text += "\n" + decisions_markdown(decisions)
    text += ("\n" + left_out_note(left_out)) if left_out else ""
    if notes:
        text = Path(notes).read_text(encoding="utf-8").rstrip() + "\n\n" + text
    saved = {
        "rows": {b: [dataclasses.asdict(r) for r in rows] for b, rows in by_behaviour.items()},
        "decisions": [dataclasses.asdict(d) for d in decisions],
        "adopted": adopted_flags(decisions),
        "left_out": left_out or {},
    }
    write_table(Path(out), text, saved)
    print(text)
    return 0
