"""The landscape check's page: a summary row per setting, then each setting's panel (experiment.landscape)."""

from __future__ import annotations

import numpy as np

from mjx_khepera._src.reporting.landscape_results import LandscapeContext, LandscapeSetting
from mjx_khepera._src.reporting.tables import markdown_table


def setting_name(overrides: dict) -> str:
    if not overrides:
        return "**base**"
    return ", ".join(f"`{k}` = {v}" for k, v in overrides.items())


def _num(value, digits: int = 3) -> str:
    return "—" if value is None or (isinstance(value, float) and not np.isfinite(value)) else f"{value:.{digits}f}"


def _pct(value) -> str:
    return "—" if value is None else f"{value:.0f}"


def summary_table(results: list[LandscapeSetting]) -> str:
    header = [
        "setting", "lamp saturates (m)", "rho, panel", "rho, evolved", "fittest quarter's success %",
        "best quarter's success %", "fittest controller: fitness, success %", "best hand-wired fitness",
        "points at the source",
    ]  # fmt: skip
    rows = [
        [
            setting_name(r.overrides),
            "—" if r.saturation_radius_m is None else _num(r.saturation_radius_m, 2),
            _num(r.spearman_rho, 2),
            _num(r.spearman_rho_evolved, 2),
            _pct(r.fittest_quarter_success_rate),
            _pct(r.best_quarter_success_rate),
            f"{_num(r.fittest.fitness)}, {_pct(r.fittest.success_rate)} ({r.fittest.kind})",
            _num(r.hand_wired_fitness),
            "**yes**" if r.points_at_source else "no",
        ]
        for r in results
    ]
    return markdown_table(header, rows)


def panel_table(result: LandscapeSetting, radius: float) -> str:
    """The hand-wired and exploiter rows, then the evolved members summed up by fitness quartile (the saturation
    column only where the source is a lamp)."""
    lamp = result.saturation_radius_m is not None
    keys = ["fitness", "success_rate", *(["success_rate_saturation"] if lamp else []), "time_s"]
    header = ["controller", "fitness", f"success % ({radius:g} m)", *(["success % (saturation)"] if lamp else []),
              "time taken s"]  # fmt: skip
    shown = {"fitness": _num, "success_rate": _pct, "success_rate_saturation": _pct, "time_s": lambda v: _num(v, 1)}
    line = lambda name, values: [name, *(shown[k](v) for k, v in zip(keys, values))]  # noqa: E731
    of = lambda row: [getattr(row, k) for k in keys]  # noqa: E731
    rows = [line(r.controller, of(r)) for r in result.rows if r.kind != "evolved"]
    evolved = sorted((r for r in result.rows if r.kind == "evolved"), key=lambda r: -r.fitness)
    for i, quarter in enumerate(np.array_split(np.arange(len(evolved)), 4) if len(evolved) >= 4 else []):
        members = [of(evolved[j]) for j in quarter]
        mean = [_mean(list(column)) for column in zip(*members)]
        rows.append(line(f"evolved members, fitness quartile {i + 1} of 4 ({len(members)})", mean))
    return markdown_table(header, rows)


def _mean(values: list) -> float | None:
    present = [v for v in values if v is not None]
    return float(np.mean(present)) if present else None


def landscape_markdown(results: list[LandscapeSetting], context: LandscapeContext) -> str:
    """The whole page: how it was made, the summary, each setting's panel."""
    lines = [
        "# Landscape check: does the objective rank controllers by success?",
        "",
        f"`{context.command}`",
        "",
        f"Every controller of the panel ran the same {context.episodes} episodes under each setting (the "
        f"evolution world, random starts, noise on; key seed {context.seed}). Fitness: the objective evolution "
        "maximises, the mean over the episodes. Success: reaching the source's success radius; the saturation "
        "column counts reaching the distance inside which a sensor facing the lamp reads its brightest (the same "
        "keys, the starts drawn outside that distance). The objective *points at the source* where Spearman's rho "
        "over the panel is at least 0.5 and the panel's fittest quarter (by fitness) succeeds within 10 points as "
        f"often as its most successful quarter. {context.panel}",
        "",
        summary_table(results),
        "",
    ]
    for r in results:
        lines += [f"## {setting_name(r.overrides)}", "", panel_table(r, r.success_radius_m), ""]
    return "\n".join(lines)
