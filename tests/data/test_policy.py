"""The dataset generator's random-action policy: valid actions, the intended mix, and exactly the
draws the datasets were generated with (recorded from the policy when it was ``World.random_action``)."""

from __future__ import annotations

import numpy as np
import pytest

from p2p_tamp.data.policy import PRIMITIVE_WEIGHTS, random_action
from p2p_tamp.sim.catalogue import bowl_scene, drawer_scene, shelf_scene
from p2p_tamp.sim.scene import Scene
from p2p_tamp.sim.world import World
from p2p_tamp.vocabulary import PRIMITIVE_PARAMETERS

pytestmark = pytest.mark.sim

Recorded = tuple[str, str, str, tuple[float, ...]]

#: rng = default_rng(42), six draws without executing them.
SHELF: tuple[Recorded, ...] = (
    ("pick_and_place", "cup_1", "shelf_high", (0.10653098671738781, -0.09729925639325449)),
    ("pick_and_toss", "box_2", "bin_1", (-0.6399378685422188, -0.2342052097863006)),
    ("pick_and_place", "cylinder_1", "shelf_low", (0.230349847313934, 0.03449282372956264)),
    ("pick_and_place", "box_2", "shelf_low", (-0.14456347745406822, 0.012554501013642)),
    ("pick_and_place", "cylinder_1", "shelf_low", (0.1393049408356098, -0.03487857331722771)),
    ("pick_and_toss", "cylinder_1", "bin_1", (-0.6057460381325812, -0.23325530963724525)),
)
BOWL: tuple[Recorded, ...] = (
    ("pick_and_place", "cup_1", "shelf_high", (0.10653098671738781, -0.09729925639325449)),
    ("pick_and_place", "cup_1", "shelf_high", (0.15440551770728694, -0.08916275820266584)),
    ("pick_and_place", "cup_1", "bowl_1", (0.0028773024016132843, 0.006455232265416612)),
    ("pick_and_place", "cup_1", "table", (0.040379536769586666, -0.5001111255189238)),
    ("pick_and_place", "bowl_1", "shelf_low", (-0.06400857402285792, 0.06589772341528645)),
    ("pick_and_place", "cup_1", "shelf_high", (-0.16482122212428837, -0.007978907963907905)),
)
DRAWER_OPEN: tuple[Recorded, ...] = (
    ("pick_and_toss", "cup_1", "bin_1", (-0.5176265845397512, -0.35466265208594877)),
    ("pick_and_place", "box_1", "drawer_1", (0.08408698404089365, -0.21641807084169137)),
    ("pick_and_place", "cup_1", "table", (0.31141454586230616, -0.17188223008355688)),
    ("pick_and_toss", "box_1", "bin_1", (-0.6130147342697138, -0.4627350939895013)),
    ("pick_and_place", "cup_1", "drawer_1", (0.04235771245383274, -0.2173322943700293)),
    ("pick_and_place", "box_1", "drawer_1", (0.12658500106574763, -0.21664849508778714)),
)
DRAWER_CLOSED: tuple[Recorded, ...] = (
    ("pick_and_toss", "cup_1", "bin_1", (-0.5176265845397512, -0.35466265208594877)),
    ("pick_and_place", "box_1", "table", (0.1906319824529577, -0.12918070841691387)),
    ("pick_and_place", "cup_1", "table", (0.31141454586230616, -0.17188223008355688)),
    ("pick_and_toss", "box_1", "bin_1", (-0.6130147342697138, -0.4627350939895013)),
    ("pick_and_place", "cup_1", "table", (0.09607678729563518, -0.1376486045469784)),
    ("pick_and_place", "box_1", "table", (0.2869784185652043, -0.13148495087787146)),
)
#: rng = default_rng(7), twelve draws in drawer_scene(0.1): every primitive and target kind.
DRAWER_LONG: tuple[Recorded, ...] = (
    ("pick_and_place", "cup_1", "drawer_1", (-0.08840350852904619, -0.23093699685904218)),
    ("open", "drawer_1", "drawer_1", (0.031158367004426438,)),
    ("pick_and_toss", "cup_1", "bin_1", (-0.5317602749029378, -0.40736565190285934)),
    ("pick_and_place", "box_1", "table", (-0.040094296705668, -0.21363552231261404)),
    ("pick_and_place", "box_1", "drawer_1", (0.0942371379868285, -0.22133462311676513)),
    ("close", "drawer_1", "drawer_1", (0.07736791361183176,)),
    ("pick_and_place", "cup_1", "table", (-0.33881859782066065, -0.2105376763566578)),
    ("pick_and_place", "cup_1", "drawer_1", (0.041573337710988895, -0.2245805691573059)),
    ("pick_and_place", "box_1", "table", (-0.22454643489072326, -0.15739036373544826)),
    ("pick_and_place", "box_1", "table", (-0.3622740033019846, -0.11598568105947635)),
    ("pick_and_place", "cup_1", "drawer_1", (0.0031497983651019856, -0.21468627530457365)),
    ("pick_and_place", "box_1", "table", (-0.2982082083039767, -0.2026568535870534)),
)


@pytest.mark.parametrize(
    ("scene", "seed", "expected"),
    [
        (shelf_scene(), 42, SHELF),
        (bowl_scene(), 42, BOWL),
        (drawer_scene(0.1), 42, DRAWER_OPEN),
        (drawer_scene(0.0), 42, DRAWER_CLOSED),
        (drawer_scene(0.1), 7, DRAWER_LONG),
    ],
    ids=["shelf", "bowl", "drawer-open", "drawer-closed", "drawer-long"],
)
def test_the_same_seed_draws_the_recorded_actions(
    scene: Scene, seed: int, expected: tuple[Recorded, ...]
) -> None:
    rng = np.random.default_rng(seed)
    with World(scene) as world:
        drawn = [random_action(world, rng) for _ in expected]
    for action, (primitive, obj, target, params) in zip(drawn, expected, strict=True):
        assert (action.primitive, action.object, action.target) == (primitive, obj, target)
        assert action.params == pytest.approx(params, rel=0, abs=1e-12)


def test_random_actions_are_valid_and_mostly_pick_and_place() -> None:
    rng = np.random.default_rng(0)
    with World(drawer_scene(0.1)) as world:
        actions = [random_action(world, rng) for _ in range(60)]
        for action in actions[:20]:
            assert len(action.params) == len(PRIMITIVE_PARAMETERS[action.primitive])
            world.apply_action(action)
    kinds = [a.primitive for a in actions]
    assert kinds.count("pick_and_place") > len(kinds) / 2
    assert {"open", "close"} & set(kinds)


def test_primitive_weights_shift_the_draws_to_the_drawer() -> None:
    rng = np.random.default_rng(0)
    weights = {**PRIMITIVE_WEIGHTS, "open": 1.0, "close": 1.0, "pick_and_toss": 0.0}
    with World(drawer_scene(0.1)) as world:
        kinds = [random_action(world, rng, weights).primitive for _ in range(60)]
    assert "pick_and_toss" not in kinds
    assert kinds.count("open") + kinds.count("close") > len(kinds) / 2
