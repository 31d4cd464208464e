"""Whether a finished run means anything: its recorded checks (summary.json's `checks` and `diverged`) against the
config's `validity` bounds. The pipeline writes the verdict into summary.json; the held-out tables judge each run
again from its recorded checks, so that every run in a table is held to the same rule."""

from __future__ import annotations

from mjx_khepera._src.config import penetration_bound_m
from mjx_khepera._src.reporting.results import Summary, Validity


def validity(summary: Summary) -> Validity:
    """Enough test episodes, few diverged worlds, no robot deep in a wall or obstacle (the bounds of the summary's
    own config); every failed check is a reason. A ValueError for a summary that recorded no checks (the earliest
    format)."""
    cfg = summary.config
    v, checks, o = cfg.validity, summary.checks, cfg.optimiser
    if checks is None:
        raise ValueError("the summary recorded no checks")
    evaluations = o.generations * o.population * len(summary.evolution.runs)
    diverged = summary.diverged_in_evolution / max(evaluations, 1)
    tested, diverged_tests = checks.test_episodes, checks.diverged_test_episodes / max(checks.test_episodes, 1)
    reasons = []
    if tested < v.min_test_episodes:
        reasons.append(f"{tested} test episodes, fewer than validity.min_test_episodes = {v.min_test_episodes}")
    for what, fraction in (("evolution's member evaluations", diverged), ("test episodes", diverged_tests)):
        if fraction > v.max_diverged_fraction:
            reasons.append(f"{100 * fraction:.1f} % of the {what} diverged (validity.max_diverged_fraction "
                           f"{100 * v.max_diverged_fraction:g} %)")  # fmt: skip
    bound = penetration_bound_m(cfg)
    if checks.max_penetration_m > bound:
        reasons.append(f"a robot went {checks.max_penetration_m * 1000:.2f} mm into a wall or obstacle "
                       f"({bound * 1000:.2f} mm allowed: validity.max_penetration_steps "
                       f"{v.max_penetration_steps:g} steps' advance)")  # fmt: skip
    return Validity(not reasons, tuple(reasons), bound)
