"""The world's configuration (`EnvConfig`): the Khepera, its sensors, the arena, the simulation, the task, the network.

Every figure that comes from the paper (Chin & Teo 2008) or from Webots' Khepera I model is a named field with its
source beside it; every choice the paper leaves open says so ("choice:"). Each section validates itself, naming the
offending key. All dataclasses are frozen and hashable, so a config's static part (`traced.static_part`) can be a
static argument of `jax.jit`; fields declared `traced` are the compiled programs' inputs instead.
"""

from __future__ import annotations

import dataclasses

from mjx_khepera._src.config.arena import ArenaConfig
from mjx_khepera._src.config.checks import (
    ConfigError,
    finite,
    in_range,
    non_negative,
    one_of,
    positive,
    table_rows,
)
from mjx_khepera._src.config.traced import equals, traced

SensorPose = tuple[float, float, float]  # x forward (m), y left (m), facing (degrees, + = left)
TableRow = tuple[float, float, float]  # Webots lookupTable row: input, output, noise fraction

# Khepera1.proto (Webots): eight IR / light sensor poses, body frame. The real robot faces
# 90, 45, 10, -10, -45, -90, 180, 180 degrees: either is defensible; this is data, not code.
WEBOTS_SENSOR_POSES: tuple[SensorPose, ...] = (
    (0.012, 0.0245, 85.0),
    (0.021, 0.0185, 45.0),
    (0.027, 0.0075, 0.0),
    (0.027, -0.0075, 0.0),
    (0.021, -0.0185, -45.0),
    (0.012, -0.0245, -85.0),
    (-0.026, -0.009, 180.0),
    (-0.026, 0.009, 180.0),
)
# Khepera1.proto and the Khepera world khepera.wbt (Blanchoud 2006): DistanceSensor "SFH900" lookupTable
# [0 1023 0, 0.05 0 0.01] and LightSensor lookupTable [0 500 0.1, 0.2 10 0.1].
KHEPERA_IR_TABLE: tuple[TableRow, ...] = ((0.0, 1023.0, 0.0), (0.05, 0.0, 0.01))
KHEPERA_LIGHT_TABLE: tuple[TableRow, ...] = ((0.0, 500.0, 0.1), (0.2, 10.0, 0.1))
ALL_SENSORS = (0, 1, 2, 3, 4, 5, 6, 7)


WALL_CONTACTS = ("slide", "stop", "solver")
ACTIVATIONS = ("sigmoid", "tanh")
SPEED_READINGS = ("command", "encoders", "motion")
WHEEL_DRIVES = ("signed", "forward")


MIN_BODY_MASS = 1e-4  # kg: a tenth of a gram; far lighter bodies have inertias MuJoCo's compiler refuses


@dataclasses.dataclass(frozen=True)
class RobotConfig:
    """The Khepera I body and drive (Webots Khepera1.proto unless said otherwise)."""

    body_radius: float = 0.0285  # m, collision cylinder radius (Khepera1.proto)
    body_height: float = 0.02  # m (Khepera1.proto)
    body_mass: float = 0.07  # kg (K-Team: about 70 g)
    # The paper-era Khepera world (khepera.wbt, "Author: Simon Blanchoud", "Date: 01 SEP 2006"): its
    # DifferentialWheels sets `wheelRadius 0.008` and `axleLength 0.053`, the fields Webots' kinematic drive moves
    # the robot by (WbDifferentialWheels.cpp). The modern Khepera1.proto's visual wheels (radius 0.0075 m, 0.052 m
    # apart) are the alternative; the ablation declared in results/ablation/notes.md compares the two.
    wheel_radius: float = 0.008  # m (khepera.wbt, 2006: wheelRadius)
    axle_length: float = 0.053  # m, wheel to wheel (khepera.wbt, 2006: axleLength)
    # rad/s. khepera.wbt sets `maxSpeed 100` in `speedUnit`s; DifferentialWheels worlds older than Webots 6 default
    # speedUnit to 0.1 rad/s (WbDifferentialWheels.cpp), giving 10 rad/s (0.08 m/s at the rim); Webots 6 and later
    # default it to 1 (100 rad/s, 0.8 m/s, which would cross the arena in about 1 s, where the paper's robots take
    # 20-40 s to reach the source: Tables 4-8). Current Webots motors: 10 rad/s (motor.md). Choice: 10, the
    # pre-6 reading; 5 and 20 rad/s are rows of the ablation declared in results/ablation/notes.md.
    max_wheel_speed: float = traced(10.0)
    # DifferentialWheels.wrl: slipNoise 0.1, each wheel's speed x (1 + U(-0.1, 0.1)) every basic step, independently
    # (WbDifferentialWheels.cpp prePhysicsStep); khepera.wbt leaves it at that default.
    slip_noise: float = traced(0.1)
    # rad/s^2: each wheel's actual speed moves towards its target by at most this x timestep per step
    # (WbDifferentialWheels.cpp prePhysicsStep). The Khepera world sets maxAcceleration 1e+06 (khepera.wbt,
    # Blanchoud 2006): instantaneous; DifferentialWheels' own default is 10 (0 -> 10 rad/s in 1 s).
    max_acceleration: float = traced(1e6)
    # What a kinematic robot does at a wall; Webots contradicts itself. "slide": pushed back out along the contact
    # normal by the depth, sliding along the wall (the only Webots code there is to read, R2019a on,
    # collideKinematicRobots; the manual's mode table: "robot slides against obstacles"). "stop": the step's
    # translation cancelled, heading kept (the same manual's text: "will not slide on a wall ... as if obstacles
    # are very rough"). "solver": MuJoCo's frictionless contact solve (mjx.step). Choice: slide, which doubles
    # phototaxis test success over stop (results/ablation/earlier.md).
    wall_contact: str = "slide"
    # Ours, not Webots': under "slide", a robot pushed by opposed contacts (a gap narrower than its body) keeps its
    # place instead of averaging the pushes and squeezing through (sim/env.py WEDGE_COSINE). Off is Webots'
    # averaged push alone. Choice: on (it stops the 3.5 mm squeeze through Table 7's 50 mm gap:
    # tests/sim/test_kinematics.py); off is a row of the ablation declared in results/ablation/notes.md.
    wedge_rule: bool = traced(True)
    sensor_poses: tuple[SensorPose, ...] = WEBOTS_SENSOR_POSES

    def validate(self, path: str) -> None:
        for name in ("body_radius", "body_height", "body_mass", "wheel_radius", "axle_length"):
            positive(getattr(self, name), f"{path}.{name}")
        if self.body_mass < MIN_BODY_MASS:  # MuJoCo refuses a body whose inertia is below its mjMINVAL
            raise ConfigError(
                f"{path}.body_mass: at least {MIN_BODY_MASS} kg (a Khepera weighs 0.07), got {self.body_mass}"
            )
        positive(self.max_wheel_speed, f"{path}.max_wheel_speed")
        positive(self.max_acceleration, f"{path}.max_acceleration")
        in_range(self.slip_noise, 0.0, 1.0, f"{path}.slip_noise")
        one_of(self.wall_contact, WALL_CONTACTS, f"{path}.wall_contact")
        if len(self.sensor_poses) != 8:
            raise ConfigError(f"{path}.sensor_poses: the Khepera has 8 sensors, got {len(self.sensor_poses)}")


@dataclasses.dataclass(frozen=True)
class SensorConfig:
    """Webots device models (WbLookupTable.cpp, WbLightSensor.cpp, WbReceiver.cpp) with Khepera1.proto's tables.

    A lookup table is Webots' rows (input, output, noise fraction): output and noise are interpolated linearly
    between rows and held past the ends, then output x (1 + noise x N(0, 1)) (WbLookupTable.cpp)."""

    ir_table: tuple[TableRow, ...] = traced(KHEPERA_IR_TABLE)  # distance (m) -> reading
    light_table: tuple[TableRow, ...] = traced(KHEPERA_LIGHT_TABLE)  # irradiance -> reading (falls as light rises)
    # The lamp (a Webots PointLight): irradiance E = (ambient + intensity x max(0, cos phi)) / (a1 + a2 d + a3 d^2)
    # for a white lamp (WbLightSensor.cpp: the three colour channels summed, then divided by 3). The paper gives
    # neither; PointLight defaults are intensity 1, attenuation 1 0 0 (no fall-off), which would saturate the
    # table everywhere (E >= 0.2), leaving no light gradient to follow. Choice (results/ablation/earlier.md): a point
    # lamp's 1/d^2 fall-off (attenuation 0 0 1), the table saturating 0.45 m from the lamp (I = 0.2 x 0.45^2):
    # the best of the lamps measured (1/d at three intensities, 1/d^2), and seen by some sensor, above its
    # noise, from across the arena ("visible from the entire environment", paper Section I).
    light_intensity: float = traced(0.04)
    light_ambient: float = traced(0.0)  # Webots PointLight default
    light_attenuation: tuple[float, float, float] = traced((0.0, 0.0, 1.0))  # 1 / (a1 + a2 d + a3 d^2)
    rf_range: float = traced(0.3)  # m: emitter range (paper, Section IV.B)
    # choice: the paper bounds S to [1, 50]; S = 1 with no packet, clip(1/r^2, 1, 50) with one.
    signal_min: float = traced(1.0)  # paper, formula (2): S in [1, 50]
    signal_max: float = traced(50.0)  # paper, formula (2)

    @property
    def ir_range(self) -> float:
        """m: the IR ray's length, the table's last distance (Webots casts the ray that far)."""
        return self.ir_table[-1][0]

    @property
    def ir_max_value(self) -> float:
        return max(row[1] for row in self.ir_table)

    @property
    def light_dark_value(self) -> float:
        return self.light_table[0][1]

    def validate(self, path: str) -> None:
        table_rows(self.ir_table, f"{path}.ir_table")
        table_rows(self.light_table, f"{path}.light_table")
        positive(self.rf_range, f"{path}.rf_range")
        for name in ("light_intensity", "light_ambient"):
            non_negative(getattr(self, name), f"{path}.{name}")
        if len(self.light_attenuation) != 3 or not all(finite(a) and a >= 0 for a in self.light_attenuation):
            raise ConfigError(f"{path}.light_attenuation: three non-negative numbers, got {self.light_attenuation!r}")
        if max(self.light_attenuation) <= 0:
            raise ConfigError(f"{path}.light_attenuation: not all zero (1 / (a1 + a2 d + a3 d^2))")
        if not (finite(self.signal_min) and finite(self.signal_max) and 0 < self.signal_min < self.signal_max):
            raise ConfigError(f"{path}.signal_min/signal_max: need 0 < signal_min < signal_max")


# Bounds that keep a config inside what can be compiled and run: an episode of at most MAX_EPISODE_STEPS physics
# steps (8.9 h of simulated time at 32 ms; the paper's longest, the moving source, is 300 s: 9 375 steps), and
# at most MAX_SOLVER_ITERATIONS solver iterations or unrolled control steps (each one more copy to compile).
MAX_EPISODE_STEPS = 1_000_000
MAX_SOLVER_ITERATIONS = 100


def check_episode_steps(seconds: float, timestep: float, path: str) -> None:
    steps = seconds / timestep
    if steps > MAX_EPISODE_STEPS:
        raise ConfigError(
            f"{path}: {seconds:g} s is {steps:,.0f} physics steps of {timestep:g} s, more than the "
            f"{MAX_EPISODE_STEPS:,} an episode may have ({MAX_EPISODE_STEPS * timestep / 3600:.1f} h)"
        )


@dataclasses.dataclass(frozen=True)
class SimConfig:
    """Time stepping and solver. A batch of small robots leaves the GPU latency bound (benchmarks/NOTES.md), so the
    step is kept lean."""

    timestep: float = 0.032  # s, physics step: Webots WorldInfo.basicTimeStep default (32 ms)
    # s: sense and act every physics step, a controller stepping by WorldInfo.basicTimeStep (32 ms). The paper gives
    # no period; the Khepera sample controllers' TIME_STEP is 64 ms (khepera_bus.c). Choice, by the declared rule on
    # 20 paired selection repeats (results/ablation/study_64ms.md): 32 ms against 64 ms, test success 74.1 %
    # against 74.0 % for phototaxis (paired +0.0 [-17.7, +16.6]: no gain) and 90.0 % [83.5, 95.8] against 82.9 %
    # for RF.
    control_period: float = 0.032
    episode_s: float = 60.0  # s, paper Table 1: "Simulation Time Steps 60s"
    noise: bool = True  # paper Table 1: "Random Noise Feature: Activated"
    solver_iterations: int = 1  # Newton iterations: each one is a solve of every contact row
    solver_ls_iterations: int = 1
    # Control steps per iteration of the episode's `lax.scan` (static: a new compiled program). On a GPU each loop
    # iteration can cost a host round trip for its predicate; unrolling k steps makes 1/k as many, at k times the
    # compile. See benchmarks/NOTES.md for what it changes in the results and in time.
    scan_unroll: int = 1
    # The most control steps whose noise is drawn together, ahead of them (episode.rollout.block_noise; static);
    # 1 draws it inside every step. The same draws whatever it is (tests/episode/test_rollout_noise.py), though XLA
    # may fuse the arithmetic around them differently (one ulp seen in a CPU run), so a resume keeps its value.
    # Choice: 1. Blocks of 15 made a generation slower on both backends: 16 % on one H200 (0.548 s against
    # 0.472 s, with 46 kernels a step instead of 51) and 7 % on the 2-core CPU (benchmarks/NOTES.md).
    noise_block: int = 1

    @property
    def substeps(self) -> int:
        return round(self.control_period / self.timestep)

    @property
    def num_control_steps(self) -> int:
        return round(self.episode_s / self.control_period)

    def validate(self, path: str) -> None:
        positive(self.timestep, f"{path}.timestep")
        positive(self.control_period, f"{path}.control_period")
        positive(self.episode_s, f"{path}.episode_s")
        ratio = self.control_period / self.timestep
        if self.num_control_steps < 1:
            raise ConfigError(f"{path}.episode_s: shorter than one control period ({self.control_period:g} s)")
        if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
            raise ConfigError(f"{path}.control_period: must be a whole multiple of {path}.timestep")
        for name in ("solver_iterations", "solver_ls_iterations", "scan_unroll", "noise_block"):
            if not 1 <= getattr(self, name) <= MAX_SOLVER_ITERATIONS:
                raise ConfigError(f"{path}.{name}: must be in [1, {MAX_SOLVER_ITERATIONS}], got {getattr(self, name)}")
        check_episode_steps(self.episode_s, self.timestep, f"{path}.episode_s")


@dataclasses.dataclass(frozen=True)
class ControllerConfig:
    """The masked 3-layer feed-forward network (paper Section II, Fig. 1). The paper names no activation and its
    chromosome holds only the two weight matrices and the bits (no biases); the family is a choice, decided by
    measurement (results/ablation/earlier.md). Biases, when off, are still carried by the genome (so variants share one
    compiled program) but multiplied by zero."""

    num_hidden: int = 15  # paper Table 1: at most 15 hidden neurons
    hidden_activation: str = traced("sigmoid", encode=equals("tanh"))  # "sigmoid" (logistic) or "tanh"
    # "sigmoid": output o in (0, 1) drives its wheel at (2 o - 1) x the maximum speed; "tanh": at tanh x maximum
    # (under the "signed" wheel drive below).
    output_activation: str = traced("sigmoid", encode=equals("tanh"))
    # How an output sets its wheel: "signed", forwards or backwards (the output's range onto [-1, 1] x the maximum
    # speed), or "forward" only (onto [0, 1]: the robot cannot reverse). The paper's robots "did not ... directly
    # rotate backwards" (Section VIII, three times) and its RF robots "did not learn to navigate with matching
    # wheel speeds, thus ... performed circular movements"; the paper says no more. Choice: see
    # results/ablation/notes.md.
    wheel_drive: str = traced("signed", encode=equals("forward"))
    # Fig. 1's chromosome has none; choice: on, which lifts RF's robustness tables from 25-98 % to 62-99 % per start
    # pose and phototaxis' test success (results/ablation/earlier.md). Off is the paper's literal chromosome.
    biases: bool = traced(True)

    def validate(self, path: str) -> None:
        if isinstance(self.num_hidden, bool) or not 1 <= self.num_hidden <= 256:
            raise ConfigError(f"{path}.num_hidden: must be in [1, 256], got {self.num_hidden}")
        one_of(self.hidden_activation, ACTIVATIONS, f"{path}.hidden_activation")
        one_of(self.output_activation, ACTIVATIONS, f"{path}.output_activation")
        one_of(self.wheel_drive, WHEEL_DRIVES, f"{path}.wheel_drive")


@dataclasses.dataclass(frozen=True)
class TaskConfig:
    """What the robot must do, how its fitness is read and what counts as success (paper Section V)."""

    behaviour: str = "rf_localization"  # a registered task (mjx_khepera._src.tasks): "phototaxis" (formula 1), ...
    # choice: success = the robot's centre within this distance of the source; None = the task's default
    # (rf_localization: the emitter range, the "signal source area" of Figs 5 and 11; phototaxis: 0.15 m).
    success_radius: float | None = traced(None)
    # Formula (1)'s L, "the value of the proximity sensor with the highest activity", over these light sensors
    # (choice: all eight, as the paper says "the" sensor with the highest activity; see results/ablation/earlier.md).
    light_sensors: tuple[int, ...] = traced(ALL_SENSORS, encode=lambda on: [i in on for i in ALL_SENSORS])  # a mask
    # V, DV, W_L, W_R of formulas (1) and (2) from "command" (the speeds the controller set), "encoders" (the
    # wheels' actual speeds after the acceleration ramp and slip noise; 0 while a wall blocks the robot, as the
    # Webots manual says of kinematic encoders) or "motion" (the wheel speeds that would roll the body from its
    # pose before the control step to its pose after it: a robot pressed into a wall moves, and so reads, only
    # what the wall lets through). The paper says only "V is the average speed of wheels". Choice: see
    # results/ablation/earlier.md and results/ablation/notes.md.
    speed_reading: str = traced("command", encode=SPEED_READINGS.index)

    def validate(self, path: str) -> None:
        if not isinstance(self.behaviour, str) or not self.behaviour:
            raise ConfigError(f"{path}.behaviour: name a task (mjx_khepera._src.tasks), got {self.behaviour!r}")
        if self.success_radius is not None:
            positive(self.success_radius, f"{path}.success_radius")
        sensors = self.light_sensors
        if not sensors or len(set(sensors)) != len(sensors) or not all(0 <= s < 8 for s in sensors):
            raise ConfigError(f"{path}.light_sensors: distinct sensor indices in 0..7, got {sensors!r}")
        one_of(self.speed_reading, SPEED_READINGS, f"{path}.speed_reading")


@dataclasses.dataclass(frozen=True)
class EnvConfig:
    """Everything that defines one simulated world and its scoring: robot, sensors, arena, time, task, network."""

    robot: RobotConfig = RobotConfig()
    sensors: SensorConfig = SensorConfig()
    arena: ArenaConfig = ArenaConfig()
    sim: SimConfig = SimConfig()
    task: TaskConfig = TaskConfig()
    controller: ControllerConfig = ControllerConfig()

    def validate(self, path: str = "env") -> EnvConfig:
        for field in dataclasses.fields(self):
            getattr(self, field.name).validate(f"{path}.{field.name}")
        self._check_body(path)
        self._check_step_length(path)
        return self

    def _check_body(self, path: str) -> None:
        """A Khepera-like body: its wheels inside it (axle at most its diameter, wheels at most its radius), and it
        at most a quarter of the arena's side across (the Khepera is 5.7 cm in the paper's 1 m arena), so random
        starts, obstacles and their gaps keep their meaning."""
        r, half = self.robot, self.arena.half
        if r.axle_length > 2 * r.body_radius:
            raise ConfigError(f"{path}.robot.axle_length: the wheels sit inside the body, at most its diameter "
                              f"({2 * r.body_radius} m) apart, got {r.axle_length}")  # fmt: skip
        if r.wheel_radius > r.body_radius:
            raise ConfigError(f"{path}.robot.wheel_radius: at most the body's radius ({r.body_radius} m), "
                              f"got {r.wheel_radius}")  # fmt: skip
        if 4 * r.body_radius > 2 * half:
            raise ConfigError(f"{path}.robot.body_radius: at most a quarter of the arena's side across "
                              f"({half / 4} m for a {2 * half} m arena), got {r.body_radius}")  # fmt: skip

    def _check_step_length(self, path: str) -> None:
        """The robot may move at most half its radius in one physics step: a longer step could carry it past a
        wall's midplane, where the contact's normal flips and the wall lets it through (1.4 cm at 32 ms is
        max_wheel_speed 53 rad/s; the Khepera's 10 rad/s moves 2.6 mm)."""
        r = self.robot
        step = r.max_wheel_speed * r.wheel_radius * self.sim.timestep * (1 + r.slip_noise)
        if step > r.body_radius / 2:
            raise ConfigError(
                f"{path}.robot.max_wheel_speed / {path}.sim.timestep: the robot would move {step * 100:.1f} cm in one "
                f"physics step, more than half its radius ({r.body_radius * 50:.2f} cm), and could pass through walls"
            )
