"""World: primitives move what they should and nothing else; reset reuses bodies; render and
perception agree with the true geometry."""

from __future__ import annotations

import numpy as np
import pytest

from p2p_tamp.sim.catalogue import bowl_scene, drawer_scene, shelf_scene
from p2p_tamp.sim.world import World
from p2p_tamp.symbolic.records import Fact
from p2p_tamp.vocabulary import PlanStep

pytestmark = pytest.mark.sim


def _positions(world: World) -> dict[str, np.ndarray]:
    return {n: world.poses()[i, :3].copy() for i, n in enumerate(world.object_names)}


def test_pick_and_place_moves_only_the_object_to_the_surface_height() -> None:
    with World(shelf_scene()) as world:
        before = _positions(world)
        result = world.apply("pick_and_place", "cylinder_1", "shelf_high", (0.1, 0.0))
        after = _positions(world)
        assert result.stable and result.moved == ("cylinder_1",)
        # z from the surface: shelf_high top (0.55) + half the cylinder's height (0.05).
        np.testing.assert_allclose(after["cylinder_1"], (0.1, 0.0, 0.60), atol=0.004)
        for name in ("box_1", "box_2", "cup_1"):
            np.testing.assert_allclose(after[name], before[name], atol=1e-3)
        assert Fact("on", ("cylinder_1", "shelf_high")) in world.pddl_facts()
        assert Fact("on", ("cylinder_1", "table")) not in world.pddl_facts()


def test_moving_the_blocker_unblocks_the_target() -> None:
    with World(shelf_scene()) as world:
        assert Fact("blocking", ("cup_1", "box_1")) in world.pddl_facts()
        world.apply("pick_and_place", "cup_1", "table", (0.2, -0.4))
        assert not any(
            f.predicate == "blocking" and f.args[1] == "box_1" for f in world.pddl_facts()
        )


def test_placing_into_an_occupied_spot_is_reported_unstable() -> None:
    with World(shelf_scene()) as world:
        result = world.apply("pick_and_place", "cylinder_1", "shelf_low", (-0.15, 0.07))
        assert result.penetration > 0.005
        assert not result.stable


def test_a_probe_measures_the_overlap_and_puts_the_world_back() -> None:
    """The same occupied spot, probed: the overlap of the pair is the execution's penetration,
    nothing else overlaps, nothing has moved after it, and only pick_and_place is probed."""
    with World(shelf_scene()) as world:
        names, before = world.object_names, _positions(world)
        overlaps = world.probe(PlanStep("pick_and_place", "cylinder_1", "shelf_low", (-0.15, 0.07)))
        after = _positions(world)
        assert all(np.array_equal(before[n], after[n]) for n in names)
        assert overlaps.shape == (len(names), len(names))
        np.testing.assert_array_equal(overlaps, overlaps.T)
        c = names.index("cylinder_1")
        deepest = int(np.argmax(overlaps[c]))
        executed = world.apply("pick_and_place", "cylinder_1", "shelf_low", (-0.15, 0.07))
        assert overlaps[c, deepest] == pytest.approx(executed.penetration, abs=1e-6)
        np.testing.assert_array_equal(overlaps, executed.overlaps)
        with pytest.raises(ValueError, match="only pick_and_place is probed"):
            world.probe(PlanStep("open", "drawer", "drawer", (0.1,)))


def test_placing_off_the_edge_falls() -> None:
    with World(shelf_scene()) as world:
        result = world.apply(
            "pick_and_place", "cup_1", "shelf_high", (0.0, -0.2)
        )  # front edge −0.15
        assert "cup_1" in result.fell and not result.stable


def test_a_bowl_carries_its_contents() -> None:
    with World(bowl_scene()) as world:
        before = _positions(world)
        result = world.apply("pick_and_place", "bowl_1", "table", (-0.2, -0.4))
        after = _positions(world)
        assert set(result.moved) == {"bowl_1", "cup_1"} and result.stable
        shift = after["bowl_1"] - before["bowl_1"]
        np.testing.assert_allclose(after["cup_1"] - before["cup_1"], shift, atol=0.01)
        np.testing.assert_allclose(after["box_1"], before["box_1"], atol=1e-3)
        facts = world.pddl_facts()
        assert (
            Fact("inside", ("cup_1", "bowl_1")) in facts
            and Fact("on", ("bowl_1", "table")) in facts
        )


def test_open_and_close_move_the_drawer_and_its_contents() -> None:
    with World(drawer_scene(0.0)) as world:
        before = _positions(world)
        result = world.apply("open", "drawer_1", "drawer_1", (0.12,))
        after = _positions(world)
        assert result.moved == ("box_1",) and result.stable
        assert world.drawer_opening == pytest.approx(0.12)
        np.testing.assert_allclose(after["drawer_1"] - before["drawer_1"], (0, -0.12, 0), atol=1e-6)
        np.testing.assert_allclose(after["box_1"] - before["box_1"], (0, -0.12, 0), atol=0.005)
        np.testing.assert_allclose(after["cup_1"], before["cup_1"], atol=1e-3)
        assert Fact("opened", ("drawer_1",)) in world.pddl_facts()
        world.apply("close", "drawer_1", "drawer_1", (0.5,))  # clipped at the closed limit
        assert world.drawer_opening == 0.0
        assert Fact("closed", ("drawer_1",)) in world.pddl_facts()
        assert Fact("inside", ("box_1", "drawer_1")) in world.pddl_facts()


def test_toss_lands_in_the_bin() -> None:
    with World(shelf_scene()) as world:
        bin_x, bin_y = world.scene.environment.bin.centre  # type: ignore[union-attr]
        result = world.apply("pick_and_toss", "cylinder_1", "bin_1", (bin_x, bin_y))
        assert result.stable
        assert Fact("inside", ("cylinder_1", "bin_1")) in world.pddl_facts()


def test_bad_arguments_are_refused() -> None:
    with World(shelf_scene()) as world:
        with pytest.raises(ValueError, match="unknown primitive"):
            world.apply("push", "cup_1", "table", (0.0, 0.0))
        with pytest.raises(ValueError, match="not movable"):
            world.apply("pick_and_place", "shelf_low", "table", (0.0, 0.0))
        with pytest.raises(ValueError, match="not a drawer"):
            world.apply("open", "cup_1", "cup_1", (0.1,))
        with pytest.raises(KeyError, match="no object"):
            world.apply("pick_and_place", "mug_7", "table", (0.0, 0.0))


def test_reset_reuses_bodies_and_restores_the_state() -> None:
    scene = shelf_scene()
    with World(scene) as world:
        client = world.client
        start = world.poses()
        world.apply("pick_and_place", "cup_1", "table", (0.2, -0.4))
        world.reset(scene)
        assert world.client == client
        np.testing.assert_allclose(world.poses(), start, atol=1e-9)
        assert world.scene == scene
        # A different scene rebuilds the bodies in the same client.
        world.reset(bowl_scene())
        assert world.object_names[:3] == ("bowl_1", "cup_1", "box_1")


def test_rendered_clouds_lie_on_the_true_objects() -> None:
    with World(shelf_scene()) as world:
        obs = world.render()
        assert obs.rgb.shape == (256, 256, 3) and obs.depth.shape == (256, 256)
        clouds = world.observe(np.random.default_rng(0))
        assert clouds.names == world.object_names
        assert clouds.points.shape == (len(world.object_names), 128, 3)
        lower, upper = world.aabbs()
        for i, name in enumerate(clouds.names):
            pts = clouds.points[i]
            # Every point is on (within 1 cm of) the object's true box.
            outside = np.maximum(np.maximum(lower[i] - pts, pts - upper[i]), 0.0)
            assert np.linalg.norm(outside, axis=1).max() < 0.01, name


def test_has_part_covers_segments_and_the_parts_that_are_not() -> None:
    with World(shelf_scene()) as world:
        assert world.has_part("cup_1") and world.has_part("shelf_low")
        assert world.has_part("bin_1") and "bin_1" not in world.object_names
        assert not world.has_part("drawer_1") and not world.has_part("mug_7")
