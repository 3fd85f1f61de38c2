"""Ground-truth predicates on hand-built scenes with known answers: each of the 14 is seen true
and false, and the PDDL facts follow (on = above ∧ contact, blocking a b = a blocks b)."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from p2p_tamp.sim.catalogue import bowl_scene, drawer_scene, shelf_scene
from p2p_tamp.sim.predicates import compute_relations, directional
from p2p_tamp.sim.world import World
from p2p_tamp.symbolic.records import Fact

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def shelf() -> Iterator[World]:
    with World(shelf_scene()) as world:
        yield world


SPATIAL_CASES = [
    # (predicate, a, b, expected)
    ("left", "box_1", "box_2", True),
    ("left", "box_2", "box_1", False),
    ("right", "box_2", "box_1", True),
    ("right", "box_1", "box_2", False),
    ("front", "cup_1", "box_1", True),
    ("front", "box_1", "cup_1", False),
    ("behind", "box_1", "cup_1", True),
    ("behind", "cup_1", "box_1", False),
    ("above", "box_1", "shelf_low", True),
    ("above", "box_1", "shelf_high", False),
    ("below", "box_1", "shelf_high", True),
    ("below", "cylinder_1", "shelf_low", True),
    ("below", "box_1", "shelf_low", False),
    ("contact", "box_1", "shelf_low", True),
    ("contact", "box_1", "box_2", False),
    ("contact", "cylinder_1", "table", True),
    ("boundary", "box_2", "shelf_low", True),
    ("boundary", "cylinder_1", "table", False),
    ("boundary", "box_2", "box_1", False),
    ("inside", "box_1", "shelf_low", False),
]


@pytest.mark.parametrize(("predicate", "a", "b", "expected"), SPATIAL_CASES)
def test_spatial_predicates_on_the_shelf_scene(
    shelf: World, predicate: str, a: str, b: str, expected: bool
) -> None:
    assert shelf.ground_truth().spatial_of(predicate, a, b) is expected


def test_unary_and_blocking_behind_on_the_shelf_scene(shelf: World) -> None:
    rel = shelf.ground_truth()
    assert rel.unary.shape == (7, 3) and rel.spatial.shape == (7, 7, 9)
    assert rel.feasibility.shape == (7, 7, 2)
    assert rel.unary_of("movable", "cup_1") and not rel.unary_of("movable", "shelf_low")
    assert not rel.unary_of("is_drawer", "shelf_low")
    # cup_1 stands in front of box_1 inside the cupboard: cup_1 blocks box_1, not the reverse.
    assert rel.feasibility_of("blocking_behind", "cup_1", "box_1")
    assert not rel.feasibility_of("blocking_behind", "box_1", "cup_1")
    # cylinder_1 is on the table, outside the constrained space: it blocks nothing.
    assert not rel.feasibility[rel.names.index("cylinder_1")].any()
    assert not rel.relation("blocking_inside").any()


def test_pddl_facts_on_the_shelf_scene(shelf: World) -> None:
    facts = shelf.pddl_facts()
    assert isinstance(facts, tuple) and all(isinstance(f, Fact) for f in facts)
    assert list(facts) == sorted(set(facts))
    assert Fact("on", ("box_1", "shelf_low")) in facts
    assert Fact("on", ("cylinder_1", "table")) in facts
    assert Fact("on", ("box_1", "table")) not in facts  # above but no contact
    assert Fact("blocking", ("cup_1", "box_1")) in facts  # cup_1 blocks box_1
    assert Fact("blocking", ("box_1", "cup_1")) not in facts
    assert not any(f.predicate in ("opened", "closed") for f in facts)


def test_inside_and_blocking_inside_with_a_bowl() -> None:
    with World(bowl_scene(on_shelf=True)) as world:
        rel = world.ground_truth()
        assert rel.spatial_of("inside", "cup_1", "bowl_1")
        assert not rel.spatial_of("inside", "bowl_1", "cup_1")
        assert rel.feasibility_of("blocking_inside", "bowl_1", "cup_1")
        assert not rel.feasibility_of("blocking_inside", "cup_1", "bowl_1")
        assert Fact("blocking", ("bowl_1", "cup_1")) in world.pddl_facts()
        assert Fact("inside", ("cup_1", "bowl_1")) in world.pddl_facts()
    with World(bowl_scene(on_shelf=False)) as world:
        rel = world.ground_truth()
        assert rel.spatial_of("inside", "cup_1", "bowl_1")
        assert not rel.feasibility_of("blocking_inside", "bowl_1", "cup_1")  # not in the cupboard


@pytest.mark.parametrize("opening", [0.0, 0.15])
def test_drawer_unary_predicates_and_facts(opening: float) -> None:
    with World(drawer_scene(opening)) as world:
        rel = world.ground_truth()
        assert rel.unary_of("is_drawer", "drawer_1")
        assert not rel.unary_of("movable", "drawer_1")
        assert rel.unary_of("drawer_open", "drawer_1") is (opening > 0)
        assert rel.spatial_of("inside", "box_1", "drawer_1")
        facts = world.pddl_facts()
        assert Fact("opened" if opening else "closed", ("drawer_1",)) in facts
        assert Fact("inside", ("box_1", "drawer_1")) in facts
        assert not rel.feasibility.any()  # no cupboard, nothing is constrained


def test_direction_cone_excludes_far_sideways_objects() -> None:
    # b at the origin; a 0.3 m to the right but 2 m behind: beyond the 80° cone of "right".
    lower = np.array([[0.25, 1.95, 0.0], [-0.05, -0.05, 0.0]])
    upper = lower + 0.1
    d = directional(lower, upper)
    assert d[0, 1, 3]  # behind(a, b)
    assert not d[0, 1, 1]  # not right(a, b)


def test_compute_relations_without_a_cupboard_has_no_blocking() -> None:
    lower = np.array([[0.0, 0.2, 0.0], [0.0, 0.0, 0.0]])
    upper = lower + 0.05
    rel = compute_relations(
        ("a_1", "b_1"),
        lower,
        upper,
        np.zeros((2, 2), dtype=bool),
        np.array([True, True]),
        np.array([False, False]),
        np.zeros(2),
        None,
        None,
    )
    assert rel.spatial_of("behind", "a_1", "b_1")
    assert not rel.feasibility.any()
