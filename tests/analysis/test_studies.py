"""The studies in analysis/ run on a finished run's folder named on their command line and print their tables."""

from __future__ import annotations

import jax
import numpy as np
import pytest

import pde
from analysis import deepest_penetration, phototaxis_misses, rf_start_poses
from mjx_khepera._src.config import to_dict
from mjx_khepera._src.experiment import assess, load_experiment, records
from mjx_khepera._src.files import write_json


def fake_run(folder, behaviour: str, key: jax.Array, runs: int = 2, members: int = 4):
    """A run's folder as the pipeline leaves it (config.json, genomes.npz), its population random."""
    cfg = load_experiment(None, [f"env.task.behaviour={behaviour}", f"optimiser.repeats={runs}"])
    inputs = 8 if behaviour == "phototaxis" else 9
    population = jax.vmap(lambda k: pde.init_population(k, members, inputs, 15, 2, min_hidden=1))(
        jax.random.split(key, runs)
    )
    objectives = np.stack([-np.linspace(0.1, 0.9, members), np.arange(1, members + 1)], -1)
    objectives = np.broadcast_to(objectives, (runs, members, 2)).astype(np.float32)
    folder.mkdir()
    write_json(folder / "config.json", to_dict(cfg))
    records.save_genomes(
        folder / "genomes.npz", population, objectives, assess.pareto_controllers(population, objectives)
    )
    return folder


@pytest.mark.slow  # two compiles of the evaluator, about 25 s each on 2 CPU cores
@pytest.mark.parametrize(
    "study, behaviour, flags",
    [
        (rf_start_poses, "rf_localization", ["--trials", "1", "--starts", "TL,CO", "--record-every", "10"]),
        (phototaxis_misses, "phototaxis", ["--trials", "2", "--runs", "1", "--record-every", "10"]),
    ],
)
def test_a_study_prints_its_table_for_a_run_named_on_the_command_line(study, behaviour, flags, key, tmp_path, capsys):
    run = fake_run(tmp_path / "run", behaviour, key)
    assert study.main([str(run), "--episode-s", "1.28", *flags]) == 0
    out = capsys.readouterr().out
    expected = ["CO:"] if study is rf_start_poses else ["| 0.15 |", "misses at 60 s: against a wall"]
    assert "controllers" in out and all(words in out for words in expected), out


@pytest.mark.slow  # one compile of the tests' evaluator
def test_deepest_penetration_lists_the_deepest_recorded_poses(key, tmp_path, capsys):
    run = fake_run(tmp_path / "run", "phototaxis", key)
    assert deepest_penetration.main([str(run), "--episode-s", "0.64", "--top", "3"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("824 episodes of 8 controllers") and lines[1].startswith("| mm | world |")
    assert len(lines) == 2 + 1 + 3 and all(line.count("|") == 7 for line in lines[1:])


def test_fitness_vs_success_judges_a_chosen_member_on_episodes_it_was_not_chosen_by(tmp_path, capsys):
    from analysis import fitness_vs_success

    header = "run,member,hidden,fitness,tests_episodes,tests_successes,start_positions_episodes,"
    header += "start_positions_successes,obstacles_episodes,obstacles_successes"
    # Run 1: the fittest member fails; member 1 is best on start poses and good in the obstacle worlds.
    members = ["1,0,1,0.9,3,0,10,0,10,1", "1,1,1,0.5,3,3,10,9,10,8", "1,2,1,0.1,3,1,10,5,10,10",
               "2,0,1,0.8,3,3,10,10,10,10", "2,1,1,0.2,3,0,10,2,10,0"]  # fmt: skip
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "controllers.csv").write_text("\n".join([header, *members]) + "\n")
    assert fitness_vs_success.main([str(tmp_path / "run")]) == 0
    out = capsys.readouterr().out
    # fittest: run 1 member 0 (start 0.0, obstacles 0.1), run 2 member 0 (1.0, 1.0)
    assert "| the fittest | 50.0 [0.0, 100.0] | 55.0 [10.0, 100.0] |" in out
    # judged on start poses, chosen in the obstacle worlds: run 1 member 2 (0.5), run 2 member 0 (1.0); and back:
    # chosen on start poses, judged in the obstacle worlds: run 1 member 1 (0.8), run 2 member 0 (1.0)
    assert "| the best in the other family | 75.0 [50.0, 100.0] | 90.0 [80.0, 100.0] |" in out
    assert "| difference: the best in the other family - the fittest | 25.0 [0.0, 50.0] | 35.0 [0.0, 70.0] |" in out
    tied = fitness_vs_success.spearman(np.array([1.0, 2.0, 3.0]), np.array([3.0, 2.0, 2.0]))
    assert tied == pytest.approx(-np.sqrt(3) / 2)  # ranks (0, 1, 2) against (2, 0.5, 0.5)
    assert fitness_vs_success.main([str(tmp_path / "nothing")]) == 2


def test_against_walls_names_the_wall_a_miss_presses_into_and_whether_it_moved():
    from analysis.phototaxis_misses import against_walls

    half, radius = 0.5, 0.0285  # touching the east wall: x = 0.4715
    end = np.array([[0.4715, 0.2, np.radians(3.0)],  # pressed into the east wall, facing it
                    [0.4715, 0.2, np.radians(90.0)],  # against it, heading north along it
                    [0.0, 0.4715, np.radians(-85.0)],  # against the north wall, facing away
                    [0.0, 0.0, 0.0]])  # fmt: skip  # in the open
    before = end.copy()
    before[1, 1] -= 0.2  # the one moving along the wall
    where = against_walls(end, before, half, radius)
    assert where["east"].tolist() == [True, True, False, False]
    assert where["north"].tolist() == [False, False, True, False]
    assert where["facing"].tolist() == [True, False, False, False]
    assert where["still"].tolist() == [True, False, True, True]
