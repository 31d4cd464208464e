"""Progress lines: the bar's first line says what `best` is and which generations this process runs (a resumed run
too), and after a few timed generations one line gives the measured time per generation and the time left."""

from __future__ import annotations

import time

from mjx_khepera._src.experiment.progress import ESTIMATE_AFTER, Progress
from mjx_khepera._src.reporting.results import GenerationRow

ROWS = [GenerationRow(1, 1, 0.5, 3, 1.0, 0, ()), GenerationRow(1, 2, None, 2, 1.0, 1, ())]


def test_a_resumed_run_names_its_generations_and_what_best_is(capsys):
    bar = Progress(100)
    bar.generation(51, ROWS)
    bar.close()
    err = capsys.readouterr().err
    assert "evolving (generations 51-100 of 100; best = " in err and "re-scored from fresh random starts" in err


def test_an_estimate_follows_the_first_timed_generations(capsys):
    bar = Progress(100)
    bar.estimate_seconds = 0.02  # a run waits ESTIMATE_SECONDS of timed generations
    for done in range(1, ESTIMATE_AFTER + 3):
        bar.generation(done, ROWS)
        time.sleep(0.01)
    bar.close()
    lines = [line for line in capsys.readouterr().err.splitlines() if "estimate:" in line]
    assert len(lines) == 1 and "s a generation" in lines[0] and "more for the evolution" in lines[0], lines


def test_the_estimate_divides_each_call_by_its_generations(capsys):
    bar = Progress(1000)
    bar.estimate_seconds = 0.05
    for done in range(1, 5 * (ESTIMATE_AFTER + 3)):  # calls of 5 generations, 0.05 s each
        bar.generation(done, ROWS, last_of_call=done % 5 == 0)
        if done % 5 == 0:
            time.sleep(0.05)
    bar.close()
    line = next(line for line in capsys.readouterr().err.splitlines() if "estimate:" in line)
    assert line.startswith("estimate: 0.01 s a generation"), line


def test_quiet_is_silent(capsys):
    bar = Progress(10, enabled=False)
    bar.phase("testing")
    for done in range(1, 10):
        bar.generation(done, ROWS)
    assert capsys.readouterr().err == ""


def test_an_estimate_made_while_the_tests_compile_is_an_upper_bound_and_a_second_follows(capsys):
    compiling = [True]
    bar = Progress(1000, warming=lambda: compiling[0])
    bar.estimate_seconds = 0.02
    for done in range(1, 4 * ESTIMATE_AFTER):
        if done == 2 * ESTIMATE_AFTER:
            compiling[0] = False  # the tests' programs are compiled: generations are quicker from here
        bar.generation(done, ROWS)
        time.sleep(0.02 if compiling[0] else 0.005)
    bar.close()
    lines = [line for line in capsys.readouterr().err.splitlines() if "estimate:" in line]
    assert len(lines) == 2, lines
    assert "while the tests compile beside it, so at most about" in lines[0], lines
    assert "now that the tests are compiled" in lines[1] and float(lines[1].split()[1]) < float(lines[0].split()[1])


def test_the_estimate_learns_as_it_goes(capsys):
    """Generations that slow down threefold after the first estimate: a revised estimate follows."""
    bar = Progress(60)
    bar.estimate_seconds = 0.02
    for done in range(1, 40):
        bar.generation(done, ROWS)
        time.sleep(0.01 if done < 3 * ESTIMATE_AFTER else 0.03)
    bar.close()
    lines = [line for line in capsys.readouterr().err.splitlines() if "estimate:" in line]
    assert len(lines) >= 2 and "(revised, from the latest generations)" in lines[-1], lines
    assert float(lines[-1].split()[1]) > 1.5 * float(lines[0].split()[1])
