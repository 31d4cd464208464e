"""The arena's configuration (`ArenaConfig`, a section of `EnvConfig`): the 1 m x 1 m walled floor of the paper's
Section IV, its obstacles, its named start poses and source spots, and the source's schedule.
"""

from __future__ import annotations

import dataclasses

from mjx_khepera._src.config.checks import ConfigError, inside, number, positive

Pose = tuple[float, float, float]  # x (m), y (m), heading (degrees, 0 = +x, counter-clockwise)


@dataclasses.dataclass(frozen=True)
class ObstacleConfig:
    """A rectangular obstacle (a box standing on the floor), axis-aligned."""

    center: tuple[float, float] = (0.0, 0.0)  # m
    half_size: tuple[float, float] = (0.1, 0.025)  # m
    height: float = 0.05  # m

    def validate(self, path: str, arena_half: float) -> None:
        for i, h in enumerate(self.half_size):
            positive(h, f"{path}.half_size[{i}]")
        positive(self.height, f"{path}.height")
        for i in range(2):
            number(self.center[i], f"{path}.center[{i}]")
            lo, hi = self.center[i] - self.half_size[i], self.center[i] + self.half_size[i]
            if lo < -arena_half or hi > arena_half:
                raise ConfigError(f"{path}.center: the obstacle reaches outside the arena (+-{arena_half} m)")


# Named places in the top view (x right, y up; the arena spans [-0.5, 0.5] m). Paper Section IV.D: TL, TR, BL, BR
# and CO; choice: 0.35 m from the centre on each axis, heading north (+y), the evolution start's heading.
DEFAULT_START_POSES: dict[str, Pose] = {
    "TL": (-0.35, 0.35, 90.0),
    "TR": (0.35, 0.35, 90.0),
    "BL": (-0.35, -0.35, 90.0),
    "BR": (0.35, -0.35, 90.0),
    "CO": (0.0, 0.0, 90.0),
}
# Source spots. Paper IV.A: the lamp "located at one corner" (choice: the top-right corner itself, so that every
# named start pose lies outside the lamp's success radius); IV.B: the emitter near the centre of one wall, behind
# the robot (choice: the south wall, 0.05 m in); IV.D / Fig. 7: the moving source's corners and centre.
DEFAULT_SOURCE_SPOTS: dict[str, tuple[float, float]] = {
    "TL": (-0.4, 0.4),
    "TR": (0.4, 0.4),
    "BL": (-0.4, -0.4),
    "BR": (0.4, -0.4),
    "CO": (0.0, 0.0),
    "S_WALL": (0.0, -0.45),
    "TR_CORNER": (0.49, 0.49),  # 1 cm in from both walls
}


@dataclasses.dataclass(frozen=True)
class ArenaConfig:
    """The 1 m x 1 m walled arena of Section IV; obstacles, start and source as named, batched variants."""

    size: float = 1.0  # m, square side (paper: "1 m^2 floor surrounded by walls")
    wall_thickness: float = 0.01  # m (choice)
    wall_height: float = 0.05  # m (choice)
    obstacles: tuple[ObstacleConfig, ...] = ()
    start: str = "CO"  # a name of start_poses, or "random"
    start_poses: dict[str, Pose] = dataclasses.field(default_factory=lambda: dict(DEFAULT_START_POSES))
    # The source follows this schedule of spot names, each for source_period_s (paper IV.D: 60 s each).
    source: tuple[str, ...] = ("S_WALL",)
    source_period_s: float = 60.0
    source_spots: dict[str, tuple[float, float]] = dataclasses.field(default_factory=lambda: dict(DEFAULT_SOURCE_SPOTS))

    def __hash__(self) -> int:  # dict fields: hash their sorted items
        return hash(
            (
                self.size,
                self.wall_thickness,
                self.wall_height,
                self.obstacles,
                self.start,
                tuple(sorted(self.start_poses.items())),
                self.source,
                self.source_period_s,
                tuple(sorted(self.source_spots.items())),
            )
        )

    @property
    def half(self) -> float:
        return self.size / 2

    def validate(self, path: str) -> None:
        positive(self.size, f"{path}.size")
        positive(self.wall_thickness, f"{path}.wall_thickness")
        positive(self.wall_height, f"{path}.wall_height")
        positive(self.source_period_s, f"{path}.source_period_s")
        for i, obstacle in enumerate(self.obstacles):
            obstacle.validate(f"{path}.obstacles[{i}]", self.half)
        for name, pose in self.start_poses.items():
            if len(pose) != 3:
                raise ConfigError(f"{path}.start_poses.{name}: [x, y, heading_deg], got {pose!r}")
            inside(pose[:2], self.half, f"{path}.start_poses.{name}")
            number(pose[2], f"{path}.start_poses.{name}[2]")
        for name, spot in self.source_spots.items():
            if len(spot) != 2:
                raise ConfigError(f"{path}.source_spots.{name}: [x, y], got {spot!r}")
            inside(spot, self.half, f"{path}.source_spots.{name}")
        if self.start != "random" and self.start not in self.start_poses:
            raise ConfigError(f"{path}.start: {self.start!r} is not one of {sorted(self.start_poses)} or 'random'")
        if not self.source:
            raise ConfigError(f"{path}.source: name at least one source spot")
        for name in self.source:
            if name not in self.source_spots:
                raise ConfigError(f"{path}.source: {name!r} is not one of {sorted(self.source_spots)}")
