"""What a primitive's execution reports, and the thresholds it is judged by. The execution
itself (teleport the manipulated object and what it carries, let the physics settle) is
:meth:`World.apply_action <p2p_tamp.sim.world.World.apply_action>`: it moves the world's own
bodies, so it is the world's method, and this module imports nothing of the world.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Final

import numpy as np

from p2p_tamp.sim.geometry import quat_to_matrix
from p2p_tamp.vocabulary import PlanStep

#: Physics steps a primitive settles for (0.125 s at the world's 240 Hz step by default): long
#: enough for a 2 mm drop to land and for an unsupported object to visibly start falling.
SETTLE_STEPS: Final = 30
#: Height above the support at which pick-and-place releases an object (m).
PLACE_CLEARANCE: Final = 0.002
#: Settling outcome thresholds: an object "fell" if it dropped more than FALL_DROP (m) or tilted
#: more than FALL_TILT_DEG; another object was "disturbed" if it moved more than DISTURB_DISTANCE
#: (m); a placement "interpenetrates" if bodies overlap by more than PENETRATION_TOLERANCE (m).
FALL_DROP: Final = 0.02
FALL_TILT_DEG: Final = 20.0
DISTURB_DISTANCE: Final = 0.01


@dataclass(frozen=True)
class PrimitiveResult:
    """What a primitive did.

    moved: objects the primitive itself moved (the object, its contents, the drawer's contents);
    commanded / achieved: (x, y, z) of the manipulated object after the teleport and after
    settling; penetration: deepest overlap (m) between bodies right after the teleport;
    fell: objects that dropped or tipped while settling; disturbed: objects other than ``moved``
    that moved while settling; stable: nothing fell and no overlap beyond the tolerance;
    overlaps: (S, S) overlap (m, ≥ 0) between every two segments right after the teleport, in
    the order of ``World.object_names`` (what a learned interpenetration predicate is taught).
    """

    action: PlanStep
    moved: tuple[str, ...]
    commanded: tuple[float, float, float]
    achieved: tuple[float, float, float]
    penetration: float
    fell: tuple[str, ...]
    disturbed: tuple[str, ...]
    stable: bool
    overlaps: np.ndarray = field(compare=False, repr=False)


def tilt_deg(q0: np.ndarray, q1: np.ndarray) -> float:
    """Angle (degrees) between the body z axes of two orientations (xyzw)."""
    z0 = quat_to_matrix(q0)[:, 2]
    z1 = quat_to_matrix(q1)[:, 2]
    return math.degrees(math.acos(float(np.clip(z0 @ z1, -1.0, 1.0))))
