"""Plots on real data (a short MJX rollout of a hand-wired vehicle, and hand-made fronts): what is drawn is where the
data says, and every figure writes a non-empty PNG. Also the Braitenberg vehicles and their `trace` (the
notebook's helpers): the trace is the very episode the rollout runs.

One evaluator and one tracer are compiled for the module (compiles dominate on a 2-core CPU).
"""

from __future__ import annotations

import jax
import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle
from mujoco import mjx

from mjx_khepera._src import tasks
from mjx_khepera._src.config import ControllerConfig, EnvConfig, TaskConfig
from mjx_khepera._src.control import braitenberg
from mjx_khepera._src.control.network import control
from mjx_khepera._src.episode.model_params import model_params
from mjx_khepera._src.episode.rollout import make_evaluator
from mjx_khepera._src.episode.trace import make_tracer
from mjx_khepera._src.reporting import plots
from mjx_khepera._src.sim.arena import compile_model, make_world, stack_worlds
from mjx_khepera._src.sim.env import Readings
from mjx_khepera._src.sim.sensors import sensor_rays
from pde.genome import hidden_units_used
from tests.conftest import small_env

CFG = small_env(episode_s=3.2)
RECORD_EVERY = 5
STARTS = ("TL", "BR", "CO")
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def episode():
    """The wall follower from three starts: (worlds, rollout stats, recorded trajectories, traces)."""
    model = mjx.put_model(compile_model(CFG))
    worlds = stack_worlds([make_world(CFG, start=s) for s in STARTS])
    genome = braitenberg.wall_follower(CFG)
    genomes = jax.tree.map(lambda x: np.broadcast_to(x, (len(STARTS),) + x.shape), genome)
    keys = jax.random.split(jax.random.key(3), len(STARTS))
    traces = make_tracer(CFG)(keys, model, genome, worlds)
    # evaluate splits its key into one per member; hand the same keys to the tracer above.
    stats, paths = make_evaluator(CFG, RECORD_EVERY)(jax.random.key(3), model, genomes, worlds)
    return worlds, stats, np.asarray(paths), traces


def _png(tmp_path, fig: Figure, name: str) -> None:
    path = plots.save(fig, tmp_path / name)
    assert path.read_bytes()[:8] == PNG_SIGNATURE and path.stat().st_size > 1000


def _rectangles(ax) -> list[Rectangle]:
    return [p for p in ax.patches if isinstance(p, Rectangle)]


def test_draw_arena_draws_every_wall_and_obstacle_where_the_world_puts_them(tmp_path):
    world = make_world(CFG, obstacle_shift=(0.05, 0.0))
    ax = plots.draw_arena(None, CFG, world)
    boxes = _rectangles(ax)
    assert len(boxes) == 4 + len(CFG.arena.obstacles)
    for box, (x, y) in zip(boxes[4:], world.obstacle_xy):
        np.testing.assert_allclose(np.add(box.get_xy(), [box.get_width() / 2, box.get_height() / 2]), (x, y))
    (circle,) = [p for p in ax.patches if isinstance(p, Circle)]
    assert circle.radius == CFG.sensors.rf_range
    np.testing.assert_allclose(circle.center, world.source_xy[0])
    _png(tmp_path, ax.figure, "arena.png")


def test_draw_arena_leaves_parked_obstacles_out_and_marks_each_source_period():
    moving = make_world(CFG, obstacles=False, source=("TL", "TR", "BR", "BL", "CO"))
    ax = plots.draw_arena(None, CFG, moving)
    assert len(_rectangles(ax)) == 4
    assert len([p for p in ax.patches if isinstance(p, Circle)]) == 5
    assert [t.get_text() for t in ax.texts if t.get_text().isdigit()] == ["1", "2", "3", "4", "5"]


def test_draw_arena_phototaxis_draws_the_lamp_with_its_success_radius():
    cfg = EnvConfig(task=TaskConfig(behaviour="phototaxis")).validate()
    ax = plots.draw_arena(None, cfg)
    (circle,) = [p for p in ax.patches if isinstance(p, Circle)]
    assert circle.radius == tasks.success_radius(cfg)


def test_draw_robot_draws_eight_rays_of_ir_range_from_the_sensors(tmp_path):
    pose = np.array([0.1, -0.2, 0.7])
    readings = np.array([0, 0, 1023, 0, 0, 0, 0, 0.0])
    ax = plots.draw_robot(None, pose, CFG, readings=readings)
    heading, *rays = ax.lines
    assert len(rays) == 8
    origins, _ = sensor_rays(np, pose, CFG.robot)
    for ray, origin in zip(rays, origins):
        (x0, x1), (y0, y1) = ray.get_xdata(), ray.get_ydata()
        np.testing.assert_allclose((x0, y0), origin, atol=1e-6)
        np.testing.assert_allclose(np.hypot(x1 - x0, y1 - y0), CFG.sensors.ir_range, rtol=1e-5)
    widths = [r.get_linewidth() for r in rays]
    assert np.argmax(widths) == 2  # the touching sensor stands out
    _png(tmp_path, plots.draw_arena(ax, CFG).figure, "robot.png")


def test_draw_trajectories_marks_each_start_and_end_of_a_real_rollout(tmp_path, episode):
    worlds, stats, paths, _ = episode
    ax = plots.draw_arena(None, CFG, jax.tree.map(lambda x: x[0], worlds))
    plots.draw_trajectories(ax, paths, labels=list(STARTS))
    lines = ax.lines[-3 * len(STARTS) :]
    for n in range(len(STARTS)):
        path, start, end = lines[3 * n : 3 * n + 3]
        np.testing.assert_allclose(path.get_xydata(), paths[n, :, :2])
        np.testing.assert_allclose(start.get_xydata()[0], worlds.start_pose[n, :2], atol=1e-6)
        np.testing.assert_allclose(end.get_xydata()[0], np.asarray(stats.final_pose)[n, :2], atol=1e-6)
        assert (start.get_marker(), end.get_marker()) == ("o", "s")
    _png(tmp_path, ax.figure, "paths.png")


def test_trace_is_the_episode_the_rollout_runs(episode):
    _, stats, paths, traces = episode
    assert not np.any(stats.diverged)
    poses = np.asarray(traces.pose)[:, ::RECORD_EVERY]
    np.testing.assert_allclose(poses, paths[:, : poses.shape[1]], atol=1e-4)
    r = traces.readings
    command, encoders = np.asarray(traces.command), np.asarray(traces.encoders)
    unread = np.zeros_like(command)  # the motion reading, which CFG's command reading ignores
    terms = tasks.step_terms(np, command, encoders, unread, r.ir, r.light, r.rf_strength, *model_params(CFG)[:2])
    mean = tasks.task_of(CFG).score(np, terms).mean(axis=-1)
    np.testing.assert_allclose(mean, stats.fitness, rtol=1e-4, atol=1e-6)


def test_plot_sensor_traces_one_panel_per_trace(tmp_path, episode):
    traces = episode[3]
    panels = {"IR": traces.readings.ir[0], "RF": traces.observation[0, :, -1], "wheels": traces.command[0]}
    axes = plots.plot_sensor_traces(traces.time_s[0], panels)
    assert [len(ax.lines) for ax in axes] == [8, 1, 2]
    np.testing.assert_allclose(axes[0].lines[0].get_xdata(), traces.time_s[0])
    _png(tmp_path, axes[0].figure, "traces.png")


def test_plot_fronts_draws_each_run_and_the_global_front_dotted(tmp_path):
    runs = [[(3, 0.4), (1, 0.2), (5, 0.5)], [(2, 0.35), (1, 0.1)]]
    ax = plots.plot_fronts(runs, [(1, 0.2), (2, 0.35), (5, 0.5)])
    *run_lines, global_line = ax.lines
    assert len(run_lines) == 2 and global_line.get_linestyle() == ":"
    np.testing.assert_array_equal(run_lines[0].get_xdata(), [1, 3, 5])  # in order of hidden units
    np.testing.assert_array_equal(run_lines[0].get_ydata(), [0.2, 0.4, 0.5])
    _png(tmp_path, ax.figure, "fronts.png")


def test_plot_hypervolume_mean_is_over_the_runs_that_reached_each_generation(tmp_path):
    ax = plots.plot_hypervolume([[1.0, 2.0, 3.0], [3.0, 4.0]])
    np.testing.assert_allclose(ax.lines[-1].get_ydata(), [2.0, 3.0, 3.0])
    _png(tmp_path, ax.figure, "hypervolume.png")


def test_save_is_atomic(tmp_path, monkeypatch):
    target = tmp_path / "out" / "figure.png"
    fig = plots.plot_hypervolume([[1.0, 2.0]]).figure
    plots.save(fig, target)
    before = target.read_bytes()

    def broken(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(fig, "savefig", broken)
    with pytest.raises(RuntimeError):
        plots.save(fig, target)
    assert target.read_bytes() == before
    assert [p.name for p in target.parent.iterdir()] == ["figure.png"]  # no temporary file left behind


@pytest.mark.parametrize("drive", ["signed", "forward"])
@pytest.mark.parametrize("behaviour", ["rf_localization", "phototaxis"])
def test_vehicles_cruise_at_rest_and_use_only_their_units(behaviour, drive):
    cfg = EnvConfig(task=TaskConfig(behaviour=behaviour), controller=ControllerConfig(wheel_drive=drive)).validate()
    build, cruise = (
        (braitenberg.wall_follower, (0.75, 0.9))
        if behaviour != "phototaxis"
        else (braitenberg.light_seeker, (0.6, 0.6))
    )
    genome = jax.tree.map(np.asarray, build(cfg))
    dark = Readings(np.zeros(8), np.full(8, cfg.sensors.light_dark_value), np.array(False), np.array(0.0), None)
    params = model_params(cfg)
    command = control(np, genome, tasks.task_of(cfg).observe(np, dark, params.world), params.controller)
    np.testing.assert_allclose(command, cruise, atol=1e-5)
    assert int(hidden_units_used(genome)) == (5 if behaviour != "phototaxis" else 3)


def test_the_one_unit_seeker_cruises_in_the_dark_and_turns_towards_the_brighter_side():
    cfg = EnvConfig(task=TaskConfig(behaviour="phototaxis")).validate()
    genome, params = jax.tree.map(np.asarray, braitenberg.one_unit_seeker(cfg, cruise=(0.6, 0.6))), model_params(cfg)
    assert int(hidden_units_used(genome)) == 1
    dark = cfg.sensors.light_dark_value
    drive = lambda light: control(np, genome, np.asarray(light) / dark, params.controller)  # noqa: E731
    np.testing.assert_allclose(drive(np.full(8, dark)), [0.6, 0.6], atol=1e-5)
    lit_left, lit_right = np.full(8, dark), np.full(8, dark)
    lit_left[[0, 1, 2]], lit_right[[3, 4, 5]] = 50.0, 50.0  # bright reads low
    assert drive(lit_left)[0] < drive(lit_left)[1] and drive(lit_right)[0] > drive(lit_right)[1]
    without = EnvConfig(task=TaskConfig(behaviour="phototaxis"), controller=ControllerConfig(biases=False)).validate()
    with pytest.raises(ValueError, match="biases"):
        braitenberg.one_unit_seeker(without)


def test_wall_follower_turns_away_from_walls_and_stops_at_the_emitter():
    genome, params = jax.tree.map(np.asarray, braitenberg.wall_follower(CFG)), model_params(CFG)
    drive = lambda ir, rf: control(np, genome, np.append(np.asarray(ir) / 1023.0, rf), params.controller)
    left_wall, right_wall = drive([800, 800, 0, 0, 0, 0, 0, 0], 0.0), drive([0, 0, 0, 0, 800, 800, 0, 0], 0.0)
    assert left_wall[0] > left_wall[1] and right_wall[0] < right_wall[1]
    np.testing.assert_allclose(drive(np.zeros(8), 1.0), [0.0, 0.0], atol=1e-5)


def test_plot_hypervolume_names_each_run_the_reference_point_and_whole_generations():
    ax = plots.plot_hypervolume([[1.0, 2.0, 3.0], [3.0, 4.0]], reference=(0.0, 16.0))
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["run 1", "run 2", "mean"]
    assert "reference point: fitness 0, 16 hidden units" in ax.get_title()
    ax.figure.canvas.draw()
    ticks = [t for t in ax.get_xticks() if ax.get_xlim()[0] <= t <= ax.get_xlim()[1]]
    assert ticks and all(float(t).is_integer() for t in ticks)


def test_plot_fronts_keeps_a_run_hidden_under_another_visible():
    same = [(2, 0.3), (4, 0.5)]
    ax = plots.plot_fronts([same, same, [(9, 0.6)]], same + [(9, 0.6)])
    run_lines = ax.lines[:3]
    assert len({line.get_marker() for line in run_lines}) == 3  # one marker each
    ax.figure.canvas.draw()
    drawn = [line.get_transform().transform(line.get_xydata())[:, 0] for line in run_lines[:2]]
    assert np.all(np.abs(drawn[0] - drawn[1]) > 1.0)  # pixels apart, the data the same
    np.testing.assert_array_equal(run_lines[0].get_xdata(), run_lines[1].get_xdata())
    assert ax.get_xlim()[1] > 9 and ax.get_title()


def test_draw_trajectories_legend_names_the_markers_and_the_success_zone():
    ax = plots.draw_arena(None, CFG, make_world(CFG, obstacles=False))
    still = np.zeros((4, 3))
    moving = np.stack([np.linspace(0, 0.2, 4), np.zeros(4), np.zeros(4)], -1)
    plots.draw_trajectories(ax, np.stack([moving, still]), labels=["a", "b"])
    names = [t.get_text() for t in ax.get_legend().get_texts()]
    assert {"a", "b (stays at its start)", "start (colour of its path)", "end"} <= set(names)
    assert any(name.startswith("success zone (r = ") for name in names)


def test_paths_figure_puts_five_panels_in_a_grid_with_the_legend_in_the_spare_cell():
    world = make_world(CFG)
    paths = np.zeros((1, 3, 3))
    fig = plots.paths_figure([(f"p{i}", world, paths) for i in range(5)], CFG, ["run 1"], "title")
    drawn = [ax for ax in fig.axes if ax.axison]
    assert len(drawn) == 5 and [ax.get_title() for ax in drawn] == [f"p{i}" for i in range(5)]
    width, height = fig.get_size_inches()
    assert width / height < 2.0  # a grid, not a strip
    (spare,) = [ax for ax in fig.axes if not ax.axison]
    assert spare.get_legend() is not None
