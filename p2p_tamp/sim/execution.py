"""Primitive execution: teleport the manipulated object (and what it carries), let the physics
settle, and report what happened.

:meth:`World.apply <p2p_tamp.sim.world.World.apply>` and :meth:`World.apply_action
<p2p_tamp.sim.world.World.apply_action>` call :func:`execute`, which reads and moves the
world's bodies through the few private World methods grouped under "used by sim.execution".
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Final

import numpy as np

from p2p_tamp.sim.geometry import CONTAINER_CLASSES, quat_to_matrix
from p2p_tamp.vocabulary import PRIMITIVE_PARAMETERS, PRIMITIVES, PlanStep

if TYPE_CHECKING:
    from p2p_tamp.sim.world import World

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
PENETRATION_TOLERANCE: Final = 0.005


@dataclass(frozen=True)
class PrimitiveResult:
    """What a primitive did.

    moved: objects the primitive itself moved (the object, its contents, the drawer's contents);
    commanded / achieved: (x, y, z) of the manipulated object after the teleport and after
    settling; penetration: deepest overlap (m) between bodies right after the teleport;
    fell: objects that dropped or tipped while settling; disturbed: objects other than ``moved``
    that moved while settling; stable: nothing fell and no overlap beyond the tolerance.
    """

    action: PlanStep
    moved: tuple[str, ...]
    commanded: tuple[float, float, float]
    achieved: tuple[float, float, float]
    penetration: float
    fell: tuple[str, ...]
    disturbed: tuple[str, ...]
    stable: bool


def execute(world: World, action: PlanStep) -> PrimitiveResult:
    """Teleport-execute ``action`` in ``world``, settle the physics, and report the outcome.

    pick_and_place(obj, surface, x, y): obj's centre goes to (x, y) and z = the surface's
    support height (top face; inner floor of bowls, bin and drawer) + obj's half height +
    PLACE_CLEARANCE; objects inside obj travel with it. pick_and_toss(obj, bin, x, y): the same
    into the bin. open/close(drawer, displacement): the drawer joint moves by ±displacement
    (clipped to its limits); objects in or on the drawer move with it.
    """
    primitive, obj = action.primitive, action.object
    target = action.target if action.target is not None else obj
    if primitive not in PRIMITIVES:
        raise ValueError(f"unknown primitive {primitive!r}; known: {', '.join(PRIMITIVES)}")
    expected = len(PRIMITIVE_PARAMETERS[primitive])
    if len(action.params) != expected:
        raise ValueError(f"{primitive} takes {expected} parameters, got {len(action.params)}")
    params = tuple(float(v) for v in action.params)
    action = PlanStep(primitive, obj, action.target, params)
    rel = world._fact_relations()
    names = rel.names
    inside = rel.relation("inside")
    on = rel.relation("above") & rel.relation("contact")
    movable = rel.relation("movable")
    part = world._part(obj)
    start_quat = {pt.name: pt.quat.copy() for pt in world._movable_parts()}
    if primitive in ("pick_and_place", "pick_and_toss"):
        if not part.movable:
            raise ValueError(f"{primitive}: {obj!r} is not movable")
        support = world._part(target)
        if support is part:
            raise ValueError(f"{primitive}: cannot place {obj!r} on itself")
        lower, upper = world.aabbs((obj, target))
        # The body origin need not be the centre of its world AABB (a tilted mesh).
        bottom_to_origin = part.position[2] - lower[0, 2]
        if support.movable and support.cls not in CONTAINER_CLASSES:
            top = upper[1, 2]  # stacking on an object: its top face
        else:
            top = lower[1, 2] + support.support
        goal = np.array([params[0], params[1], top + bottom_to_origin + PLACE_CLEARANCE])
        delta = goal - part.position
        carried = [names[i] for i in np.flatnonzero(inside[:, names.index(obj)])]
        moved = (obj, *carried)
        for name in moved:
            world._shift(name, delta)
    else:
        if part.cls != "drawer":
            raise ValueError(f"{primitive}: {obj!r} is not a drawer")
        sign = 1.0 if primitive == "open" else -1.0
        old = world.drawer_opening
        world._set_drawer(old + sign * params[0])
        shift = np.array([0.0, -(world.drawer_opening - old), 0.0])
        d = names.index(obj)
        # Riders: what is in or on the drawer, and what is inside those (a cup in a bowl).
        riders = {int(i) for i in np.flatnonzero(inside[:, d] | on[:, d])}
        riders |= {int(i) for r in list(riders) for i in np.flatnonzero(inside[:, r])}
        moved = tuple(names[i] for i in sorted(riders) if movable[i])
        for name in moved:
            world._shift(name, shift)
        goal = part.position.copy()
    penetration = world._penetration(moved)
    commanded = goal.copy()
    after_teleport = {pt.name: pt.position.copy() for pt in world._movable_parts()}
    fell, disturbed = _settle_and_compare(world, after_teleport, start_quat, moved)
    achieved = world._part(obj).position
    return PrimitiveResult(
        action,
        tuple(moved),
        (float(commanded[0]), float(commanded[1]), float(commanded[2])),
        (float(achieved[0]), float(achieved[1]), float(achieved[2])),
        penetration,
        tuple(fell),
        tuple(disturbed),
        not fell and penetration <= PENETRATION_TOLERANCE,
    )


def _tilt_deg(q0: np.ndarray, q1: np.ndarray) -> float:
    """Angle (degrees) between the body z axes of two orientations (xyzw)."""
    z0 = quat_to_matrix(q0)[:, 2]
    z1 = quat_to_matrix(q1)[:, 2]
    return math.degrees(math.acos(float(np.clip(z0 @ z1, -1.0, 1.0))))


def _settle_and_compare(
    world: World,
    positions: dict[str, np.ndarray],
    quats: dict[str, np.ndarray],
    moved: tuple[str, ...],
) -> tuple[list[str], list[str]]:
    """Settle `world`; the objects that fell (dropped or tipped from `positions`, `quats`) and
    those not in `moved` that were disturbed."""
    world._settle(world.settle_steps)
    fell, disturbed = [], []
    for pt in world._movable_parts():
        start = positions[pt.name]
        tilt = _tilt_deg(quats[pt.name], pt.quat)
        if start[2] - pt.position[2] > FALL_DROP or tilt > FALL_TILT_DEG:
            fell.append(pt.name)
        elif pt.name not in moved and np.linalg.norm(pt.position - start) > DISTURB_DISTANCE:
            disturbed.append(pt.name)
    return fell, disturbed


def unsettled(world: World) -> tuple[str, ...]:
    """Objects that fall or slide when `world` is left alone (a scene not at rest): settles
    the world, so call it on a throwaway one."""
    positions = {pt.name: pt.position.copy() for pt in world._movable_parts()}
    quats = {pt.name: pt.quat.copy() for pt in world._movable_parts()}
    fell, disturbed = _settle_and_compare(world, positions, quats, ())
    return tuple(fell + disturbed)
