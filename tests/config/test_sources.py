"""The defaults that come from the paper (On and Teo, Table 1 and Sections IV-VIII) or from Webots, pinned to their
sources: a change to one of them is a model change, made by measurement and declared where it is made."""

from __future__ import annotations

from mjx_khepera._src.config import DEFAULT, EnvConfig
from pde import PDEParams


def test_table_1_the_evolution():
    o, controller = DEFAULT.optimiser, DEFAULT.env.controller
    assert (o.generations, o.population, o.repeats) == (100, 30, 10)  # generations, population, repeated simulations
    assert controller.num_hidden == 15  # "maximum number of hidden units permitted ... 15"
    assert (PDEParams().crossover_rate, PDEParams().mutation_rate) == (0.7, 0.01)  # 70 % crossover, 1 % mutation
    assert (DEFAULT.env.sim.episode_s, DEFAULT.env.sim.noise) == (60.0, True)  # "60s", "Random Noise ... Activated"


def test_sections_vii_viii_the_tests():
    e = DEFAULT.evaluation
    assert (e.test_trials, e.robustness_trials) == (3, 10)  # "for three times"; "for 10 times" per environment
    assert e.start_positions == ("TL", "TR", "BL", "BR", "CO")  # Table 6's five start poses
    assert e.obstacle_shift_m == 0.05  # Table 7: X+0.05, X-0.05, Z+0.05, Z-0.05
    assert e.moving_source == ("TL", "TR", "BR", "BL", "CO") and e.moving_source_period_s == 60.0  # Table 8


def test_section_iv_and_formula_2_the_rf_receiver():
    sensors = EnvConfig().sensors
    assert sensors.rf_range == 0.3  # the emitter's range (Section IV.B)
    assert (sensors.signal_min, sensors.signal_max) == (1.0, 50.0)  # formula (2): S = [1, 50]


def test_webots_time_stepping():
    sim = EnvConfig().sim
    assert sim.timestep == 0.032  # WorldInfo.basicTimeStep's default, 32 ms
    assert sim.control_period == sim.timestep  # a controller stepping by basicTimeStep (chosen over khepera_bus.c's
    # 64 ms TIME_STEP by the ablation, results/ablation/study_64ms.md)
