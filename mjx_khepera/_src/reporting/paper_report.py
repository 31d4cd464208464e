"""The whole paper's report (`mjx-khepera paper`): both experiments' tables beside the paper's Tables 2-8 in
one report.md, with the hand-wired ceiling beside each experiment's tests, and a summary.json with the command's
wall time and each experiment's headline."""

from __future__ import annotations

import os
from pathlib import Path

from mjx_khepera._src.files import write_text
from mjx_khepera._src.reporting import report
from mjx_khepera._src.reporting.heldout_tables import ceiling_text
from mjx_khepera._src.reporting.landscape_results import HandWiredCeiling
from mjx_khepera._src.reporting.result_files import read_summary, write_paper_summary

TITLES = {"phototaxis": "Phototaxis (Sections IV.A, VI.A, VII.A)", "rf_localization": "RF-localization (IV.B-VIII)"}


def _relink(text: str, folder: Path, out: Path) -> str:
    """The experiment's image links, from the paper report's folder."""
    return text.replace("](", f"]({os.path.relpath(folder, out)}/")


def write_paper_report(
    out: Path, folders: dict[str, Path], wall_s: float, ceilings: dict[str, HandWiredCeiling] | None = None
) -> None:
    """`ceilings` (behaviour -> `landscape.hand_wired_ceiling`): the hand-wired vehicles' figures, put beside each
    experiment's tests."""
    summaries = {b: read_summary(f / "summary.json") for b, f in folders.items()}
    devices = sorted({s.timing.device for s in summaries.values()})
    parts = [
        "# Chin & Teo (2008), reproduced: both experiments beside the paper's Tables 2-8",
        f"Both experiments in {wall_s:.0f} s on {', '.join(devices)} (one command, `mjx-khepera paper`). "
        "Each section below is that experiment's own report.md without its header; its folder holds the plots, "
        "summary.json, generations.csv, controllers.csv and genomes.npz.",
    ]
    for behaviour, summary in summaries.items():
        sections = [report.front_section(summary), report.tests_section(summary)]
        if (ceiling := (ceilings or {}).get(behaviour)) is not None:
            sections.append(ceiling_text(ceiling))
        sections += [report.readings_section(summary), report.robustness_section(summary)]
        body = "\n\n".join(sections).replace("\n## ", "\n### ").replace("## ", "### ", 1)
        parts.append(f"## {TITLES.get(behaviour, behaviour)}\n\n" + _relink(body, folders[behaviour], out))
    write_text(out / "report.md", "\n\n".join(parts) + "\n")
    relative = {b: (s, Path(os.path.relpath(folders[b], out))) for b, s in summaries.items()}  # from the report
    write_paper_summary(out / "summary.json", wall_s, relative)
