"""Do the committed results come out of this code byte for byte? `python benchmarks/identity.py OUT` (about an hour on
2 CPU cores) reproduces, into OUT:

- the smoke run (configs/smoke.yaml) and a short phototaxis run at the paper's settings (2 repeats x 2
  generations, every test of Tables 4-8), whole: summary.json up to its timing and provenance, controllers.csv,
  genomes.npz and generations.csv;
- the tests of the committed paper runs (results/phototaxis, results/rf_localization) from their genomes.npz, as
  the pipeline runs them (the tests' key, so the same episodes): their tables as summary.json holds them, and
  controllers.csv;
- every report section and comparison row, the comparison and held-out tables and the paper report of the
  committed results (the committed ablation's runs are of the earliest format, which the ablation table never
  read);

and prints each file's SHA-256 beside the one identity.json records (the code of commit 7028b96, before the typed
results and the shared control step, on the 2-core development CPU; identity.md says what it covers). XLA's CPU
code depends on the processor, so another machine may differ in the last bits of a float: compare there against
its own run of the older commit.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import io
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).parents[1]
RECORDED = Path(__file__).with_name("identity.json")
SHORT = ["optimiser.generations=2", "optimiser.repeats=2", "name=phototaxis_short"]
TABLES = ("sections.md", "comparison.md", "comparison.json", "comparison_earlier.md", "comparison_earlier.json",
          "heldout.md", "heldout.json", "paper/report.md", "paper/summary.json", "fitness_vs_success.md")  # fmt: skip


def run(config: str, out: Path, sets: list[str]) -> None:
    flags = [a for s in sets for a in ("--set", s)]
    command = [sys.executable, "-m", "mjx_khepera", "run", "--config", config, "--out", str(out), "--quiet", *flags]
    subprocess.run([*command, "--no-cache"], check=True, cwd=ROOT)


def run_hashes(folder: Path) -> dict[str, str]:
    """A run's files: summary.json without timing and provenance (written as summary.json is), the rest as bytes."""
    summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    kept = {k: v for k, v in summary.items() if k not in ("timing", "provenance")}
    out = {"summary.json": _sha(json.dumps(kept, indent=1).encode())}
    return out | {name: _sha((folder / name).read_bytes()) for name in ("controllers.csv", "genomes.npz",
                                                                        "generations.csv")}  # fmt: skip


def retest(run_folder: Path, out: Path) -> dict[str, str]:
    """A committed run's tests again from its genomes, as the pipeline ran them."""
    from mjx_khepera._src.config import with_defaults
    from mjx_khepera._src.evolution.settings import run_plan, run_settings
    from mjx_khepera._src.experiment import assess, check, retest
    from mjx_khepera._src.files import write_json
    from mjx_khepera._src.reporting.csv_files import write_controllers
    from mjx_khepera._src.reporting.result_files import results_json
    from mjx_khepera._src.sim.arena import mjx_model

    out.mkdir(parents=True, exist_ok=True)
    cfg = check(with_defaults(json.loads((run_folder / "config.json").read_text(encoding="utf-8"))))
    plan = run_plan(cfg)
    final = retest.load_final(run_folder / "genomes.npz")
    tested = assess.assess(assess.tests_key(plan), mjx_model(cfg.env), *final, run_settings(plan), plan)
    write_json(out / "sections.json", results_json(tested.results))
    write_controllers(out / "controllers.csv", tested.controllers)
    return {name: _sha((out / name).read_bytes()) for name in ("sections.json", "controllers.csv")}


def tables(out: Path) -> dict[str, str]:
    """Every report section and table the committed results give, in one file."""
    import analysis.fitness_vs_success as studies
    from mjx_khepera._src.config import with_defaults
    from mjx_khepera._src.reporting import comparison, heldout_tables, paper_report, report
    from mjx_khepera._src.reporting.result_files import read_summary

    results, text = ROOT / "results", []
    out.mkdir(parents=True, exist_ok=True)
    for path in sorted(results.rglob("summary.json")):
        if path.parent.name == "paper":
            continue
        s = read_summary(path)
        text += [report.front_section(s), report.tests_section(s), report.robustness_section(s)]
        text += [report.readings_section(s)] if s.readings else []
        text += [report.header_section(s, with_defaults(s.config))]
        row = dataclasses.asdict(comparison.row(s))
        text.append(json.dumps({k: v for k, v in row.items() if k not in ("run", "hypervolume_at")}, default=str))
    (out / "sections.md").write_text("\n".join(text), encoding="utf-8")
    g = lambda pattern: sorted(str(p) for p in results.glob(pattern))  # noqa: E731
    with contextlib.redirect_stdout(io.StringIO()):
        paper = [str(results / "phototaxis"), *g("baselines/phototaxis_*"), str(results / "rf_localization")]
        comparison.compare([*paper, *g("baselines/rf_localization_*")], str(out / "comparison.md"))
        comparison.compare(g("baselines/earlier/*"), str(out / "comparison_earlier.md"))
        held_out = [str(results / "phototaxis"), str(results / "rf_localization"), *g("heldout/*")]
        heldout_tables.heldout(held_out, str(out / "heldout.md"))
    runs = {"phototaxis": results / "phototaxis", "rf_localization": results / "rf_localization"}
    paper_report.write_paper_report(out / "paper", runs, 1.0)
    members = studies.load_members([results / "phototaxis", results / "heldout" / "phototaxis"])
    (out / "fitness_vs_success.md").write_text(studies.report(members), encoding="utf-8")
    return {name: _sha((out / name).read_bytes()) for name in TABLES}


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def main(out: Path) -> int:
    found = {}
    run(str(ROOT / "configs" / "smoke.yaml"), out / "smoke", [])
    found["smoke"] = run_hashes(out / "smoke")
    run(str(ROOT / "configs" / "phototaxis.yaml"), out / "phototaxis_short", SHORT)
    found["phototaxis_short"] = run_hashes(out / "phototaxis_short")
    for name in ("rf_localization", "phototaxis"):
        found[f"{name}_tests"] = retest(ROOT / "results" / name, out / f"{name}_tests")
    found["tables"] = tables(out / "tables")
    recorded = json.loads(RECORDED.read_text(encoding="utf-8"))["before"]
    same = True
    for group, files in found.items():
        for name, digest in files.items():
            was = recorded.get(group, {}).get(name)
            same &= digest == was
            verdict = "same" if digest == was else "DIFFERENT"
            print(f"{verdict}  {group}/{name}  {digest[:16]}  (recorded {was and was[:16]})")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1])))
