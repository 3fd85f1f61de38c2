"""Exact world AABBs from a body's hull points, and the predicates that depend on them."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from p2p_tamp.sim.catalogue import shelf_scene
from p2p_tamp.sim.geometry import (
    CYLINDER_SIDES,
    hull_aabbs,
    hull_points,
    load_obj,
    object_pieces,
    quat_to_matrix,
    world_aabbs,
)
from p2p_tamp.sim.world import World


def _axis_angle(axis: tuple[float, float, float], degrees: float) -> np.ndarray:
    unit = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    half = math.radians(degrees) / 2
    return np.array([*(unit * math.sin(half)), math.cos(half)])


def test_an_unrotated_body_spans_its_size_box() -> None:
    for cls, size in (
        ("box", (0.06, 0.08, 0.1)),
        ("cylinder", (0.08, 0.08, 0.1)),
        ("bowl", (0.06, 0.08, 0.1)),
        ("mug", (0.06, 0.08, 0.1)),
    ):
        lower, upper = hull_aabbs(
            [hull_points(object_pieces(cls, size))], np.zeros((1, 3)), np.array([[0, 0, 0, 1.0]])
        )
        # A cylinder's circumscribed prism may exceed its radius by 1/cos(π/sides) − 1.
        slack = 0.04 * (1 / math.cos(math.pi / CYLINDER_SIDES) - 1) + 1e-9
        assert np.allclose(upper[0], np.array(size) / 2, atol=slack), cls
        assert np.allclose(lower[0], -np.array(size) / 2, atol=slack), cls


def test_a_turned_cylinder_keeps_its_round_footprint() -> None:
    # The rotated size box of a cylinder turned 45° about z is √2 too wide; the hull is not.
    pieces = object_pieces("cylinder", (0.08, 0.08, 0.1))
    quat = _axis_angle((0, 0, 1), 45)[None]
    _, upper = hull_aabbs([hull_points(pieces)], np.zeros((1, 3)), quat)
    assert upper[0, 0] == pytest.approx(0.04, rel=0.006)
    assert world_aabbs(np.zeros((1, 3)), quat, np.array([[0.08, 0.08, 0.1]]))[1][0, 0] > 0.056


def test_a_tilted_mesh_aabb_is_that_of_its_vertices() -> None:
    (piece,) = object_pieces("mug", (0.06, 0.09, 0.08))
    vertices = load_obj(piece.mesh_file).vertices * np.asarray(piece.dims) + piece.offset
    quat = _axis_angle((1, 1, 0), 28)
    position = np.array([0.1, -0.2, 0.4])
    world = vertices @ quat_to_matrix(quat[None])[0].T + position
    lower, upper = hull_aabbs([hull_points((piece,))], position[None], quat[None])
    assert np.allclose(lower[0], world.min(0)) and np.allclose(upper[0], world.max(0))
    box_lower, box_upper = world_aabbs(position[None], quat[None], np.array([[0.06, 0.09, 0.08]]))
    assert np.all(box_lower[0] <= lower[0] + 1e-12) and np.all(upper[0] <= box_upper[0] + 1e-12)


@pytest.mark.sim
def test_a_tilted_cylinder_touching_the_shelf_is_above_it_and_blocks() -> None:
    # A cylinder tilted 50° about a diagonal stands where cup_1 does, in front of box_1 on
    # shelf_low, its shape touching the board. Its rotated size box dips below the board's
    # centre, which made it "not above" the shelf and so blocking nothing (7 % of the objects
    # touching shelf_low in the old test set, mostly tilted meshes, were labelled that way).
    scene = shelf_scene()
    cup = next(o for o in scene.objects if o.name == "cup_1")
    size = (0.08, 0.08, 0.06)
    quat = _axis_angle((1, 1, 0), 50)
    hull = hull_points(object_pieces("cylinder", size)) @ quat_to_matrix(quat[None])[0].T
    shelf_top = 0.30
    position = (cup.position[0], cup.position[1], shelf_top - hull[:, 2].min() + 0.0005)
    tilted = dataclasses.replace(
        cup,
        name="cylinder_2",
        cls="cylinder",
        size=size,
        position=position,
        orientation=tuple(quat),
    )
    objects = tuple(tilted if o.name == "cup_1" else o for o in scene.objects)
    with World(dataclasses.replace(scene, objects=objects)) as world:
        rel = world.ground_truth()
        lower, _ = world.aabbs()
        board_centre = (lower[rel.names.index("shelf_low"), 2] + shelf_top) / 2
        box_bottom = world_aabbs(np.array([position]), quat[None], np.array([size]))[0][0, 2]
        assert box_bottom < board_centre  # with the size box, "above" (lo_a ≥ c_b) failed
        assert rel.spatial_of("above", "cylinder_2", "shelf_low")
        assert rel.feasibility_of("blocking_behind", "cylinder_2", "box_1")
