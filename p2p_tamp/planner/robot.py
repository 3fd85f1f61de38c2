"""What the planner's episodes need of a robot: observe, execute a step, say where things are.

The simulator (`p2p_tamp.sim.robot.SimRobot`) is one such robot; a real one implements the same
four members. Episodes (open loop, closed loop, memory, a second look into a drawer) drive a
robot only through this protocol.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from p2p_tamp.perception.observation import Observation
from p2p_tamp.planner.records import PlanStep
from p2p_tamp.symbolic.records import Fact


@dataclass(frozen=True)
class LookAt:
    """A second view: from `distance` m away from `target` (world frame, m), `azimuth` degrees
    about z (0 looks along +y) and `elevation` degrees above the horizon, like a wrist camera."""

    target: tuple[float, float, float]
    distance: float
    azimuth: float
    elevation: float


@dataclass(frozen=True)
class Executed:
    """What executing one step did: the deepest overlap it caused (m), the objects that fell,
    and whether it was stable (nothing fell, overlap within the robot's tolerance)."""

    penetration: float
    fell: tuple[str, ...]
    stable: bool


class Robot(Protocol):
    #: overlap (m) beyond which an executed step counts as interpenetrating
    penetration_tolerance: float

    def observe(self, look: LookAt | None = None) -> Observation:
        """What the robot's camera (or a second view, `look`) shows now."""
        ...

    def execute(self, step: PlanStep) -> Executed:
        """Run one primitive (world-frame parameters)."""
        ...

    def positions(self) -> dict[str, np.ndarray]:
        """Movable objects' positions (3,) (m, world frame) as the robot knows them, and each
        drawer's offset (3,) from its closed pose."""
        ...

    def facts(self) -> frozenset[Fact]:
        """The geometric facts that hold now, as the robot judges them (for the success check)."""
        ...
