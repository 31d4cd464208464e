"""Bad configuration gives a clear ConfigError naming the key, before anything is compiled."""

from __future__ import annotations

import pytest

from mjx_khepera._src.config import ConfigError, EnvConfig, apply_overrides, from_dict, to_dict


def build(data: dict) -> EnvConfig:
    return from_dict(EnvConfig, data, "env").validate()


def test_defaults_validate_and_round_trip():
    cfg = EnvConfig().validate()
    assert build(to_dict(cfg)) == cfg
    assert hash(build(to_dict(cfg))) == hash(cfg)


@pytest.mark.parametrize(
    "data, names",
    [
        ({"robot": {"wheel_radius": 0.01, "wheel_raduis": 1}}, ["env.robot", "wheel_raduis"]),
        ({"sim": {"episode_s": "long"}}, ["env.sim.episode_s", "number"]),
        ({"sim": {"noise": 1}}, ["env.sim.noise", "true or false"]),
        ({"sim": {"solver_iterations": 1.5}}, ["env.sim.solver_iterations", "integer"]),
        ({"arena": {"start": "MIDDLE"}}, ["env.arena.start", "MIDDLE", "TL"]),
        ({"arena": {"source": ["NOWHERE"]}}, ["env.arena.source", "NOWHERE"]),
        ({"arena": {"obstacles": [{"center": [0.45, 0.0], "half_size": [0.1, 0.1]}]}}, ["env.arena.obstacles[0]"]),
        ({"arena": {"obstacles": [{"half_size": [-0.1, 0.1]}]}}, ["env.arena.obstacles[0].half_size[0]"]),
        ({"arena": {"size": -1.0}}, ["env.arena.size", "positive"]),
        ({"robot": {"axle_length": 0}}, ["env.robot.axle_length"]),
        ({"sensors": {"rf_range": -0.3}}, ["env.sensors.rf_range"]),
        ({"sim": {"control_period": 0.05}}, ["env.sim.control_period", "multiple"]),
        ({"arena": {"start_poses": {"TL": [2.0, 0.0, 0.0]}}}, ["env.arena.start_poses.TL", "outside"]),
        ({"sim": []}, ["env.sim", "mapping"]),
    ],
)
def test_bad_config_names_the_key(data, names):
    with pytest.raises(ConfigError) as error:
        build(data)
    for name in names:
        assert name in str(error.value)


def test_overrides_parse_values_and_reject_malformed():
    data = apply_overrides({"sim": {"episode_s": 60.0}}, ["sim.episode_s=5", "task.behaviour=phototaxis"])
    cfg = build(data)
    assert cfg.sim.episode_s == 5.0 and cfg.task.behaviour == "phototaxis"
    with pytest.raises(ConfigError, match="KEY=VALUE"):
        apply_overrides({}, ["sim.episode_s"])


def test_experiment_rejects_a_start_pose_inside_a_shifted_obstacle():
    from mjx_khepera._src.experiment import load_experiment

    with pytest.raises(ConfigError, match=r"obstacles\[0\].*BR"):
        load_experiment(None, ["env.arena.obstacles=[{center: [0.3, -0.35], half_size: [0.02, 0.05]}]"])
    with pytest.raises(ConfigError, match="config.optimiser: unknown key"):
        load_experiment(None, ["optimiser.generatoins=3"])


@pytest.mark.parametrize(
    "override, names",
    [
        ("env.task.behaviour=dancing", ["env.task.behaviour", "dancing", "phototaxis"]),
        ("optimiser.algorithm=cmaes", ["optimiser.algorithm", "cmaes", "weighted_de"]),
        ("env.controller.hidden_activation=relu", ["env.controller.hidden_activation", "relu", "tanh"]),
        ("env.robot.wall_contact=sticky", ["env.robot.wall_contact", "sticky", "slide"]),
        ("env.robot.max_acceleration=-1", ["env.robot.max_acceleration", "positive"]),
        ("env.sensors.light_attenuation=[0, 0, -1]", ["env.sensors.light_attenuation", "non-negative"]),
        ("env.sensors.ir_table=[[0.05, 1023, 0], [0.0, 0, 0.01]]", ["env.sensors.ir_table", "increase"]),
        ("env.task.light_sensors=[0, 9]", ["env.task.light_sensors", "0..7"]),
        ("env.arena.start_poses.TR=[0.45, 0.45, 90.0]", ["start_poses.TR", "success radius"]),
    ],
)
def test_registries_and_model_settings_name_the_key(override, names):
    """What needs a registry (task, algorithm) or a model choice is checked at load, naming the key."""
    from mjx_khepera._src.experiment import load_experiment

    cfg = "configs/phototaxis.yaml" if "start_poses" in override else None
    with pytest.raises(ConfigError) as error:
        load_experiment(cfg, [override])
    for name in names:
        assert name in str(error.value)


def test_the_penetration_bound_is_two_steps_of_the_runs_fastest_drive_and_earlier_fixed_bounds_load():
    """The bound scales with the drive (a sweep's fastest variant), and configs written with the earlier fixed
    validity.max_penetration_m (3 mm) still load, under the current rule."""
    from mjx_khepera._src.config import penetration_bound_m, with_defaults

    earlier = with_defaults({"validity": {"max_penetration_m": 0.003, "min_test_episodes": 2}})
    assert earlier.validity.min_test_episodes == 2 and earlier.validity.max_penetration_steps == 2.0
    assert penetration_bound_m(earlier) == pytest.approx(2 * 10.0 * 0.008 * 0.032 * 1.1)
    faster = with_defaults({"sweep": [{"seed": 0}, {"env.robot.max_wheel_speed": 20.0}]})
    assert penetration_bound_m(faster) == pytest.approx(2 * penetration_bound_m(earlier))
    with pytest.raises(ConfigError, match="validity.max_penetration_steps"):
        with_defaults({"validity": {"max_penetration_steps": -1.0}})
