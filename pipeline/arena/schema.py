"""Structured-config schemas of the arena's own files: ``conf/arena``, ``conf/robot``, ``conf/rf``.

Hydra checks types and keys against these (:mod:`pipeline.runtime.schema` registers them
inside every stage's schema); values are checked by the components that read them
(:func:`~pipeline.arena.layout.validate_layout`, the robot's and the RF's constructors).
"""

from dataclasses import dataclass, field

from omegaconf import MISSING


@dataclass
class CylinderSchema:
    """A round obstacle of an arena layout."""

    centre: list[float] = MISSING
    radius: float = MISSING


@dataclass
class WallSchema:
    """A rectangular wall of an arena layout."""

    start: list[float] = MISSING
    end: list[float] = MISSING
    thickness: float = MISSING


@dataclass
class StartSchema:
    """The start region of an arena layout."""

    x: list[float] = MISSING
    y: list[float] = MISSING
    yaw: list[float] = MISSING


@dataclass
class ArenaSchema:
    """``conf/arena/*.yaml``."""

    name: str = MISSING
    copies: int = MISSING
    boundary: list[float] = MISSING
    light: list[float] = MISSING
    start: StartSchema = MISSING
    cylinders: list[CylinderSchema] = field(default_factory=list)
    walls: list[WallSchema] = field(default_factory=list)


@dataclass
class ActionSchema:
    """One discrete action of the robot."""

    name: str = MISSING
    turn: float = MISSING


@dataclass
class RobotSchema:
    """``conf/robot/*.yaml``."""

    radius: float = MISSING
    step: float = MISSING
    actions: list[ActionSchema] = MISSING
    sensor_angles: list[float] = MISSING
    sensor_range: float = MISSING


@dataclass
class RFSchema:
    """``conf/rf/*.yaml``: the universal RF."""

    k_min: float = MISSING
    k_max: float = MISSING
    max_steps: int = MISSING
