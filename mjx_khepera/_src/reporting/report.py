"""report.md: our results beside the paper's Tables 2-8, with the fronts, hypervolume and test paths as PNGs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from mjx_khepera._src.config import ExperimentConfig, moving_source_config
from mjx_khepera._src.evolution.algorithms import algorithm_of
from mjx_khepera._src.files import write_text
from mjx_khepera._src.reporting import plots, published
from mjx_khepera._src.reporting.comparison import sweep_markdown
from mjx_khepera._src.reporting.results import PlottedPaths, Rate, Summary
from mjx_khepera._src.reporting.tables import bootstrap_interval, markdown_table, spread
from mjx_khepera._src.tasks import success_radius

FAMILIES = ("start_positions", "obstacles", "moving_source")


def _num(value, digits: int = 2) -> str:
    return "—" if value is None else f"{value:.{digits}f}"


def _provenance(summary: Summary) -> str:
    made = summary.provenance
    if made is None:
        return ""
    versions = ", ".join(f"{k} {v}" for k, v in made.versions.items())
    code = f"; model code {made.model_code}" if made.model_code else ""
    flags = f"; XLA flags `{made.xla_flags}`" if made.xla_flags else ""
    return f"Made with {versions}; commit {made.git_commit or 'unknown'}{code}{flags}."


def front_section(summary: Summary) -> str:
    behaviour = summary.behaviour
    ours = [[g.hidden, _num(g.fitness, 4), g.run] for g in summary.evolution.global_front]
    theirs = [[h, f] for f, h in published.GLOBAL_FRONT.get(behaviour, [])]
    per_run = [
        [
            r,
            ", ".join(str(p.hidden) for p in run.front),
            _num(max((p.fitness for p in run.front), default=None), 4),
        ]
        for r, run in enumerate(summary.evolution.runs, start=1)
    ]
    return "\n\n".join(
        [
            "## Evolution: the global Pareto front (paper Tables 2, 3; Figs 8, 9)",
            "Ours (fitness is the mean per-step score, in [0, 1] for phototaxis and [0, 50] for RF; the paper's "
            "scores are on another, unstated scale, so compare the hidden-unit counts, not the numbers):",
            markdown_table(["hidden units", "fitness", "run"], ours),
            "Paper:",
            markdown_table(["hidden units", "fitness score"], theirs),
            "Each run's final front:",
            markdown_table(["run", "hidden units on the front", "best fitness"], per_run),
            "![fronts](fronts.png)\n\n![hypervolume](hypervolume.png)",
        ]
    )


def protocol_words(summary: Summary) -> str:
    """Which seeds made the figures: held-out ones (they chose nothing) or the selection seeds."""
    p = summary.protocol
    if p is None:
        return "Seeds: not recorded."
    seeds = p.run_seeds
    span = f"{min(seeds)}-{max(seeds)}" if len(seeds) > 1 else str(seeds[0])
    chosen = f"{p.selection_seeds[0]}-{p.selection_seeds[1]}"
    if p.seeds == "held-out":
        return f"**Seeds: held-out** ({span}): no model choice was made on them (choices use seeds {chosen})."
    return (
        f"**Seeds: selection** ({span}): model choices are made on seeds {chosen}, so these figures are not "
        "held-out; compare the paper with a held-out run."
    )


def _interval(rates: list[Rate]) -> str:
    ci = bootstrap_interval([r.success_rate for r in rates if r.episodes])
    return "—" if ci is None else f"[{ci[0]:.1f}, {ci[1]:.1f}]"


def _mean_interval(rates: list[Rate]) -> str:
    """The mean over runs of each run's rate, and its 95 % bootstrap interval."""
    mean = spread([r.success_rate for r in rates if r.episodes]).mean
    return f"{_num(mean, 1)} {_interval(rates)}"


def tests_section(summary: Summary) -> str:
    behaviour, tests, reading = summary.behaviour, summary.tests, summary.reading
    rows = []
    theirs_by_run = published.TESTS.get(behaviour, []) + [(None, None)] * len(tests.trials)
    for row, theirs in zip(tests.trials, theirs_by_run):
        r = row.rate
        rows.append([row.run, row.controllers, _num(r.success_rate), _num(r.time_taken_s), r.episodes, r.diverged,
                     _num(theirs[0]), _num(theirs[1])])  # fmt: skip
    avg, paper_avg = tests.average, published.TESTS_AVERAGE.get(behaviour, (None, None))
    ci = _interval([t.rate for t in tests.trials])
    rows.append(["**average**", "", f"{_num(avg.success_rate)} {ci}", _num(avg.time_taken_s), "", "",
                 *map(_num, paper_avg)])  # fmt: skip
    header = ["run", "controllers", "success %", "time taken s", "episodes", "diverged", "paper success %",
              "paper time s"]  # fmt: skip
    return "\n\n".join(
        [
            "## Testing in the evolution environment (paper Tables 4, 5; Figs 10, 11)",
            f"Tested: the `{reading}` reading (below: all three). {protocol_words(summary)} The average's 95 % "
            "interval is a bootstrap over the runs.",
            markdown_table(header, rows),
            "![test paths](paths_tests.png)",
        ]
    )


READING_WORDS = {
    "front": "each run's Pareto front (dominance)",
    "paper": "the paper's step-3.2 set: optimal in at least one objective",
    "population": "each run's whole final population",
}


def readings_section(summary: Summary) -> str:
    """The three readings of "all Pareto controllers generated" side by side, with the paper's denominators."""
    behaviour, readings = summary.behaviour, summary.readings
    trials = summary.config.evaluation.test_trials
    rows = []
    for name, r in readings.items():
        sizes = [t.rate.episodes for t in r.trials]
        robust = [spread([v.success_rate for v in r.robustness.get(f, {}).values()]).mean for f in FAMILIES]
        rows.append(
            [
                f"`{name}`: {READING_WORDS.get(name, name)}",
                f"{min(sizes)}-{max(sizes)}" if sizes else "—",
                f"{_num(r.average.success_rate)} {_interval([t.rate for t in r.trials])}",
                _num(r.average.time_taken_s),
                " / ".join(_num(v, 1) for v in robust),
            ]
        )
    theirs = published.TEST_DENOMINATORS.get(behaviour)
    if theirs:
        rate, time = published.TESTS_AVERAGE[behaviour]
        rows.append(["the paper", " or ".join(map(str, theirs)), _num(rate), _num(time), "—"])
    header = ["tested set", "episodes per run", "success % [95 % interval]", "time taken s",
              "robustness % (start / obstacles / moving)"]  # fmt: skip
    return "\n\n".join(
        [
            "## Which controllers were tested: three readings",
            f"Every final member was tested ({trials} episodes each in the evolution environment); each reading is a "
            "subset of those episodes. The paper's episodes per run are read from its rates (Table 4's are "
            "multiples of 1/81 or 1/27, Table 5's of 1/30).",
            markdown_table(header, rows),
            "![tested sets](tested_sets.png)",
        ]
    )


def plot_tested_sets(out: Path, summary: Summary) -> None:
    """Histogram of episodes per run under each reading, the paper's denominators marked."""
    fig = Figure(figsize=(6.4, 3.4), layout="constrained")
    ax = fig.add_subplot()
    sizes = {name: [t.rate.episodes for t in r.trials] for name, r in summary.readings.items()}
    top = max([s for v in sizes.values() for s in v] + [90])
    bins = np.arange(0, top + 4, 3) - 0.5
    ax.hist(list(sizes.values()), bins=bins, label=[f"{n} reading" for n in sizes], alpha=0.8)
    for i, d in enumerate(published.TEST_DENOMINATORS.get(summary.behaviour, ())):
        ax.axvline(d, color="k", linestyle="--", linewidth=1, label="the paper's (from its rates)" if i == 0 else None)
    ax.set(xlabel="test episodes per run", ylabel="runs", title="How many episodes each run's rate stands on")
    ax.yaxis.get_major_locator().set_params(integer=True)
    ax.legend(fontsize=8)
    plots.save(fig, out / "tested_sets.png")


def robustness_section(summary: Summary) -> str:
    titles = {
        "start_positions": "Different start positions (paper Table 6; Fig. 13)",
        "obstacles": "Two obstacles, moved (paper Table 7; Fig. 15)",
        "moving_source": "Moving source (paper Table 8, 60 s at each spot; here {period:g} s; Fig. 17)",
    }
    period = summary.config.evaluation.moving_source_period_s
    robust_in_paper = summary.behaviour in published.ROBUSTNESS_BEHAVIOURS
    reading = summary.robustness_reading
    by_run = summary.readings[reading].robustness_by_run if reading in summary.readings else ()
    parts = []
    for family, table in summary.robustness.items():
        theirs = published.ROBUSTNESS[family] if robust_in_paper else {}
        rows = [
            [
                name,
                _num(r.success_rate),
                _mean_interval([run[family][name] for run in by_run if name in run.get(family, {})]),
                _num(r.time_taken_s),
                r.episodes,
                r.diverged,
                *map(_num, theirs.get(name, (None, None))),
            ]
            for name, r in table.items()
        ]
        header = ["environment", "success % (pooled)", "mean over runs [95 % interval]", "time taken s", "episodes",
                  "diverged", "paper success %", "paper time s"]  # fmt: skip
        note = "" if robust_in_paper else "The paper ran its robustness tests for RF-localization only. "
        words = f"{note}Tested: the `{reading}` reading. {protocol_words(summary)}"
        if family == "moving_source":
            words += _spots_at_the_start(summary.config)
        parts.append(
            f"## {titles[family].format(period=period)}\n\n{words}\n\n{markdown_table(header, rows)}\n\n"
            f"![{family}](paths_{family}.png)"
        )
    return "\n\n".join(parts)


def _spots_at_the_start(config: ExperimentConfig) -> str:
    """A caveat for each spot of the moving source within the success radius of the robot's start: a robot still
    near its start when the source arrives there succeeds at once, whatever its controller."""
    env = config.env
    arena, radius = env.arena, success_radius(env)
    if arena.start not in arena.start_poses:
        return ""  # a random start
    x, y, _ = arena.start_poses[arena.start]
    near = [s for s in dict.fromkeys(config.evaluation.moving_source)
            if np.hypot(arena.source_spots[s][0] - x, arena.source_spots[s][1] - y) <= radius]  # fmt: skip
    if not near:
        return ""
    return (
        f" The source's spot {', '.join(near)} lies within the success radius ({radius:g} m) of the robot's start "
        f"({arena.start}): a robot still near its start when the source arrives there succeeds at once."
    )


def _settings(algorithm, params) -> str:
    """The algorithm's params in words: Table 1's "crossover 0.7, mutation 0.01" where it has those rates."""
    if {"crossover_rate", "mutation_rate"} <= set(params._fields):
        return f"crossover {params.crossover_rate}, mutation {params.mutation_rate}"
    return algorithm.describe(params)


def header_section(summary: Summary) -> str:
    cfg = summary.config
    o, t, algorithm, validity = cfg.optimiser, summary.timing, algorithm_of(cfg), summary.validity
    invalid = validity is not None and not validity.valid
    warning = "**THIS RUN IS INVALID**: " + "; ".join(validity.reasons) + ".\n\n" if invalid else ""
    radius = success_radius(cfg.env)
    return "\n\n".join(
        [
            f"# {_title(cfg.name, summary.behaviour)} with {algorithm.label}\n\n{warning}".rstrip(),
            f"{o.repeats} repeats x {o.generations} generations x population {o.population}, "
            f"{_episode_words(cfg.env.sim)}, {_settings(algorithm, algorithm.params(o))}, "
            f"{cfg.env.controller.num_hidden} hidden units at most, noise {'on' if cfg.env.sim.noise else 'off'}. "
            f"Device: {t.device}; compile {t.compile_s:.1f} s, evolution {t.evolution_s:.1f} s{_over(t.sittings)}, "
            f"tests {t.tests_s:.1f} s, total {t.total_s:.1f} s. {_provenance(summary)}",
            f"**Success**: the robot's centre within {radius:g} m of the source. **Time taken**: the first such "
            "moment (s from the episode's start), averaged over successful episodes only. Diverged episodes count as "
            f"failures and are listed. Member evaluations that diverged during evolution: "
            f"{summary.diverged_in_evolution}.",
            protocol_words(summary),
            *_short_run_note(o.generations),
        ]
    )


def _episode_words(sim) -> str:
    """The episodes' length as simulated: whole control periods (episode_s rounded to them, said where it was)."""
    simulated = sim.num_control_steps * sim.control_period
    if abs(simulated - sim.episode_s) <= 1e-6 * sim.episode_s:
        return f"{sim.episode_s:g} s episodes"
    periods = f"{sim.num_control_steps} control periods of {sim.control_period:g} s"
    return f"{simulated:g} s episodes ({periods}: episode_s {sim.episode_s:g} rounded)"


def _title(name: str, behaviour: str) -> str:
    """The report's title: the run's name and its behaviour, once where they are the same."""
    return behaviour if name == behaviour else f"{name}: {behaviour}"


SHORT_RUN = 50  # generations below which a run checks the pipeline, not the science (the paper runs 100)


def _over(sittings: int) -> str:
    """A resumed run's seconds add up its sittings: say how many."""
    return f" over {sittings} sittings" if sittings > 1 else ""


def _short_run_note(generations: int) -> list[str]:
    if generations >= SHORT_RUN:
        return []
    return [f"*{generations} generations is far too few to evolve the behaviour (the paper runs 100): success rates "
            "near 0 % are expected here; this run checks the pipeline, not the science.*"]  # fmt: skip


def write_plots(out: Path, summary: Summary, plotted: PlottedPaths) -> None:
    """fronts.png, hypervolume.png and the paths' figures, each panel in the world its paths ran in."""
    cfg, runs = summary.config, summary.evolution.runs
    fronts = [[(p.hidden, p.fitness) for p in run.front] for run in runs]
    global_front = [(g.hidden, g.fitness) for g in summary.evolution.global_front]
    plots.save(plots.plot_fronts(fronts, global_front).figure, out / "fronts.png")
    hypervolume = np.array([run.hypervolume for run in runs], dtype=float)
    reference = (0.0, cfg.env.controller.num_hidden + 1.0)  # evolution.generation.hypervolume_reference
    plots.save(plots.plot_hypervolume(hypervolume, reference=reference).figure, out / "hypervolume.png")
    labels = plotted.labels
    shown, tested = len(plotted.tests.paths), sum(row.controllers for row in summary.tests.trials)
    some = f"the {shown} fittest of {tested}" if shown < tested else f"all {tested}"
    title = f"Tests in the evolution environment:\n{some} tested controllers"
    title += "\n(as many as evaluation.num_trajectories)" if shown < tested else ""
    tests = [("", plotted.tests.world, plotted.tests.paths)]
    _paths_figure(out / "paths_tests.png", cfg, tests, labels.tests, title)
    if plotted.start_positions:
        panels = [(f"start {p.name}", p.world, p.paths) for p in plotted.start_positions]
        title = "Robustness: other start positions (the fittest tested controller)"
        _paths_figure(out / "paths_start_positions.png", cfg, panels, labels.robustness, title)
    if plotted.obstacles:
        words = lambda name: SHIFT_WORDS[name[:2]] if name != "original" else "in place"  # noqa: E731
        panels = [(f"{p.name}: {words(p.name)}", p.world, p.paths) for p in plotted.obstacles]
        title = "Robustness: obstacles moved (the fittest tested controller)\n"
        title += "in the paper's Webots axes, X is our y (up) and Z our -x (left)"
        _paths_figure(out / "paths_obstacles.png", cfg, panels, labels.robustness, title)
    if plotted.moving_source is not None:
        moving = moving_source_config(cfg)
        panels = [("", plotted.moving_source.world, plotted.moving_source.paths)]
        title = f"Robustness: a source that moves every {moving.env.arena.source_period_s:g} s"
        _paths_figure(out / "paths_moving_source.png", moving, panels, labels.moving_source, title)


SHIFT_WORDS = {"X+": "moved up (+y)", "X-": "moved down (-y)", "Z+": "moved left (-x)", "Z-": "moved right (+x)"}


def _paths_figure(path: Path, cfg: ExperimentConfig, panels: list, labels=None, title: str = "") -> None:
    """One arena panel per (title, world, paths), in a grid; the paths' legend (which run, how many hidden units)
    once (plots.paths_figure)."""
    plots.save(plots.paths_figure(panels, cfg.env, labels, title), path)


def write_report(out: Path, summary: Summary, plotted: PlottedPaths) -> None:
    write_plots(out, summary, plotted)
    plot_tested_sets(out, summary)
    sections = [header_section(summary), front_section(summary), tests_section(summary)]
    if summary.readings:
        sections.append(readings_section(summary))
    if summary.sweep:
        title = "## Sweep: the variants side by side (runs are numbered across the variants)"
        sections.append(f"{title}\n\n{sweep_markdown(summary.sweep)}")
    text = "\n\n".join(sections + [robustness_section(summary)])
    write_text(out / "report.md", text + "\n")
