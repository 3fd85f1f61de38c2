"""The random-action policy of the dataset generator: which primitive, object and target to try
next in a world, and where.

Mostly pick-and-place onto the shelves and the table in front of the cupboard (so the data shows
informative relation changes); also into bowls, an open drawer, the bin, and drawer open/close.
Datasets depend on the exact sequence of draws from ``rng`` here: changing the weights, the order
of the choices or the order of the draws changes every dataset generated from a seed.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Final

import numpy as np

from p2p_tamp.sim.environment import BIN, DRAWER, SHELF_HIGH, SHELF_LOW, TABLE
from p2p_tamp.sim.geometry import CONTAINER_CLASSES
from p2p_tamp.sim.scene import Scene
from p2p_tamp.sim.world import World
from p2p_tamp.vocabulary import PlanStep

#: Weight of each primitive, where the scene has what it needs (a bin; a drawer).
PRIMITIVE_WEIGHTS: Final = {
    "pick_and_place": 0.75,
    "pick_and_toss": 0.08,
    "open": 0.1,
    "close": 0.07,
}
#: Weight of each pick-and-place target; every movable container other than the object gets
#: CONTAINER_WEIGHT, an open drawer DRAWER_WEIGHT.
TABLE_WEIGHT: Final = 0.3
SHELF_LOW_WEIGHT: Final = 0.45
SHELF_HIGH_WEIGHT: Final = 0.15
DRAWER_WEIGHT: Final = 0.1
CONTAINER_WEIGHT: Final = 0.1
#: The drawer is a place target only when open wider than this (m).
DRAWER_TARGET_OPENING: Final = 0.08
#: Smallest open/close displacement drawn (m); the largest is the drawer's travel.
MIN_DISPLACEMENT: Final = 0.03
#: Margin (m) kept between the object's footprint and the edge of the target's.
FOOTPRINT_MARGIN: Final = 0.005
#: Bowls: the object goes to the bowl's centre ± this (m) in x and y.
CONTAINER_JITTER: Final = 0.01


def _draw(rng: np.random.Generator, choices: list[tuple[str, float]]) -> str:
    weights = np.array([w for _, w in choices])
    return choices[int(rng.choice(len(choices), p=weights / weights.sum()))][0]


def random_action(
    world: World, rng: np.random.Generator, weights: Mapping[str, float] = PRIMITIVE_WEIGHTS
) -> PlanStep:
    """A random primitive with sensible continuous parameters for ``world``'s current state.

    weights: every primitive's weight (default PRIMITIVE_WEIGHTS); pick_and_place's must be
    positive, since every scene has it. Positions are uniform over the target's free footprint.
    """
    scene = world.scene
    cabinet = scene.environment.cabinet
    choices = [("pick_and_place", weights["pick_and_place"])]
    if world.has_part(BIN):
        choices.append(("pick_and_toss", weights["pick_and_toss"]))
    if cabinet is not None:
        choices += [(name, weights[name]) for name in ("open", "close")]
    primitive = _draw(rng, choices)
    if primitive in ("open", "close"):
        assert cabinet is not None
        displacement = float(rng.uniform(MIN_DISPLACEMENT, cabinet.max_opening))
        return PlanStep(primitive, DRAWER, DRAWER, (displacement,))
    movable = world.movable_names
    obj = movable[int(rng.integers(len(movable)))]
    target = BIN if primitive == "pick_and_toss" else _draw(rng, _place_targets(world, scene, obj))
    x, y = _sample_on(world, scene, target, obj, rng)
    return PlanStep(primitive, obj, target, (x, y))


def _place_targets(world: World, scene: Scene, obj: str) -> list[tuple[str, float]]:
    targets = [(TABLE, TABLE_WEIGHT)]
    if world.has_part(SHELF_LOW):
        targets += [(SHELF_LOW, SHELF_LOW_WEIGHT), (SHELF_HIGH, SHELF_HIGH_WEIGHT)]
    if scene.environment.cabinet is not None and world.drawer_opening > DRAWER_TARGET_OPENING:
        targets.append((DRAWER, DRAWER_WEIGHT))
    for other in scene.objects:
        if other.cls in CONTAINER_CLASSES and other.name != obj:
            targets.append((other.name, CONTAINER_WEIGHT))
    return targets


def _sample_on(
    world: World, scene: Scene, target: str, obj: str, rng: np.random.Generator
) -> tuple[float, float]:
    """(x, y) on ``target``'s exposed footprint where ``obj``'s footprint fits."""
    lower, upper = world.aabbs((obj, target))
    half = (upper[0, :2] - lower[0, :2]) / 2 + FOOTPRINT_MARGIN
    lo, hi = lower[1, :2].copy(), upper[1, :2].copy()
    containers = {o.name for o in scene.objects if o.cls in CONTAINER_CLASSES}
    if target == TABLE:
        # The table is huge: use the strip in front of the cupboard (or of the origin).
        cup = scene.environment.cupboard
        cx, front, width = (
            (0.0, 0.0, 0.6) if cup is None else (cup.centre[0], cup.front_y, cup.width)
        )
        lo = np.array([cx - width / 2 - 0.1, front - 0.4])
        hi = np.array([cx + width / 2 + 0.1, front - 0.03])
    elif target in containers:
        centre = (lo + hi) / 2
        return (
            float(centre[0] + rng.uniform(-CONTAINER_JITTER, CONTAINER_JITTER)),
            float(centre[1] + rng.uniform(-CONTAINER_JITTER, CONTAINER_JITTER)),
        )
    elif target == DRAWER:
        cab = scene.environment.cabinet
        assert cab is not None
        hi[1] = min(hi[1], cab.centre[1] - cab.depth / 2)  # exposed part of the tray only
    lo, hi = lo + half, hi - half
    hi = np.maximum(hi, lo)
    return (float(rng.uniform(lo[0], hi[0])), float(rng.uniform(lo[1], hi[1])))


#: Probes (`probe_placement`): the share placed beside another object on the target, and how far
#: beyond touching (m, per axis) such a placement may fall.
NEAR_SHARE: Final = 0.8
NEAR_REACH: Final = 0.02


def probe_placement(world: World, rng: np.random.Generator) -> PlanStep:
    """A pick_and_place to probe for interpenetration (`World.probe`): a random movable object
    onto the table or a shelf (or an open drawer), with NEAR_SHARE of the placements drawn
    within NEAR_REACH of touching another object on that target, the rest uniform over it as
    `random_action` draws them. Near placements are where a CEM's candidates are judged."""
    scene = world.scene
    movable = world.movable_names
    obj = movable[int(rng.integers(len(movable)))]
    containers = {o.name for o in scene.objects if o.cls in CONTAINER_CLASSES}
    targets = [t for t in _place_targets(world, scene, obj) if t[0] not in containers]
    target = _draw(rng, targets)
    lower, upper = world.aabbs((*movable, target))
    centres, half = (lower + upper)[:, :2] / 2, (upper - lower)[:, :2] / 2
    lo, hi = lower[-1, :2], upper[-1, :2]
    i = movable.index(obj)
    beside = [
        j
        for j in range(len(movable))
        if j != i
        and np.all((centres[j] >= lo) & (centres[j] <= hi))
        and abs(lower[j, 2] - upper[-1, 2]) < NEAR_REACH  # resting on the target's top
    ]
    if beside and rng.random() < NEAR_SHARE:
        j = beside[int(rng.integers(len(beside)))]
        reach = half[i] + half[j] + NEAR_REACH
        x, y = centres[j] + rng.uniform(-reach, reach)
        return PlanStep("pick_and_place", obj, target, (float(x), float(y)))
    x, y = _sample_on(world, scene, target, obj, rng)
    return PlanStep("pick_and_place", obj, target, (x, y))
