"""`--extents crop`: each movable object's cloud is cut to the box the extent decoder reads from
it before the model reads the scene (`detect.state.crop_to_extents`)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from p2p_tamp.data.problems import load_problem_scene
from p2p_tamp.detect.state import (
    CROP_MARGIN,
    MAP_MARGIN,
    crop_to_extents,
    crop_to_map,
    standing_on,
)
from p2p_tamp.model.checkpoint import load_checkpoint
from p2p_tamp.model.extent import SCALE, TRIM, ExtentConfig, ExtentDecoder
from p2p_tamp.perception.scene_map import MapBox, SceneMap
from p2p_tamp.planner.plan import Planner, PlannerConfig
from p2p_tamp.planner.problem import load_planning_problem
from p2p_tamp.sim.robot import SimRobot
from tests.conftest import PROBLEMS

ROOT = PROBLEMS.parent
PACKING = PROBLEMS / "test" / "packing" / "packing-4-0.pddl"

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def decoder_shifting(
    feature_dim: int, centre: float | tuple[float, ...], half: float | tuple[float, ...]
) -> ExtentDecoder:
    """A decoder that reads every cloud's own box, moved by `centre` and grown by `half` (m,
    on each axis or per axis): its last layer's bias alone (the weights are zero)."""
    decoder = ExtentDecoder(ExtentConfig(feature_dim)).eval()
    last = decoder.net[-1]
    assert isinstance(last, torch.nn.Linear)
    with torch.no_grad():
        last.bias[:3] = torch.as_tensor(centre) / SCALE
        last.bias[3:] = torch.as_tensor(half) / SCALE
    return decoder


def test_crop_cuts_a_cloud_to_its_box_and_keeps_what_the_box_misses() -> None:
    model = load_checkpoint(ROOT / "learned_models" / "delta").model
    rng = np.random.default_rng(0)
    points = rng.uniform(-0.05, 0.05, (3, 128, 3)).astype(np.float32)
    points[2] += 0.5  # another object, not to be cut
    use = np.array([True, True, False])
    dim = model.config.feature_dim

    # The cloud's own box: every point inside, nothing changes.
    same, boxes = crop_to_extents(model, decoder_shifting(dim, 0.0, 0.0), points, use, rng)
    np.testing.assert_array_equal(same, points)
    np.testing.assert_allclose(boxes[:, 0], points.min(1), atol=1e-6)
    np.testing.assert_allclose(boxes[:, 1], points.max(1), atol=1e-6)

    # A box 2 cm smaller on each side: the cut clouds keep their number of points, all inside.
    cut, boxes = crop_to_extents(model, decoder_shifting(dim, 0.0, -0.02), points, use, rng)
    assert cut.shape == points.shape
    for i in (0, 1):
        assert np.abs(cut[i]).max() <= 0.03 + CROP_MARGIN + 1e-6
        assert len(np.unique(cut[i], axis=0)) < 128  # fewer points, repeated
    np.testing.assert_array_equal(cut[2], points[2])
    # the boxes are the decoder's reading of the clouds as given, not of the cut ones
    np.testing.assert_allclose(boxes[:2, 1], points[:2].max(1) - 0.02, atol=1e-6)
    np.testing.assert_allclose(boxes[2, 1], points[2].max(0))

    # A box 1 m away misses the cloud: it is kept whole.
    missed, _ = crop_to_extents(model, decoder_shifting(dim, 1.0, 0.0), points, use, rng)
    np.testing.assert_array_equal(missed, points)


def test_crop_stretches_an_eroded_cloud_to_fill_its_box() -> None:
    """An eroded mask's cloud whose sides lie inside its box is stretched to reach them (here
    its base, 2 cm below, and one side, 1 cm out), the other sides kept; a side within TRIM is
    left where it is."""
    model = load_checkpoint(ROOT / "learned_models" / "delta").model
    rng = np.random.default_rng(0)
    points = rng.uniform(-0.05, 0.05, (2, 128, 3)).astype(np.float32)
    dim = model.config.feature_dim
    for drop, side, filled in ((0.02, 0.01, True), (TRIM / 2, TRIM / 2, False)):
        # the box's bottom `drop` and its low x side `side` out of the cloud's, the rest on it
        decoder = decoder_shifting(dim, (-side / 2, 0.0, -drop / 2), (side / 2, 0.0, drop / 2))
        out, boxes = crop_to_extents(model, decoder, points, np.array([True, False]), rng)
        np.testing.assert_array_equal(out[1], points[1])
        np.testing.assert_array_equal(out[0, :, 1], points[0, :, 1])
        np.testing.assert_allclose(out[0].max(0), points[0].max(0), atol=1e-6)
        reached = boxes[0, 0] if filled else points[0].min(0)
        np.testing.assert_allclose(out[0].min(0), reached, atol=1e-6)
        assert (np.argsort(out[0, :, 2]) == np.argsort(points[0, :, 2])).all()  # the order kept


def test_crop_stretches_only_what_stands_on_a_mapped_surface() -> None:
    """An object in an open drawer shows its top alone, as in the training data: with the map's
    surfaces given, only a box that stands on one of them is filled."""
    table = MapBox("table", "table", (0.0, 0.0, -0.025), (3.0, 3.0, 0.05))
    on_table = np.array([[0.0, 0.0, 0.001], [0.05, 0.05, 0.1]])
    assert standing_on(on_table, (table,))
    assert not standing_on(np.add(on_table, (0.0, 0.0, 0.04)), (table,))  # a drawer's floor
    assert not standing_on(np.add(on_table, (2.0, 0.0, 0.0)), (table,))  # beside the table
    model = load_checkpoint(ROOT / "learned_models" / "delta").model
    rng = np.random.default_rng(0)
    points = rng.uniform(-0.05, 0.05, (1, 128, 3)).astype(np.float32)
    decoder = decoder_shifting(model.config.feature_dim, (0.0, 0.0, -0.01), (0.0, 0.0, 0.01))
    use = np.array([True])
    for bottom, filled in ((0.45, False), (0.07, True)):  # the box's bottom 2 cm under the cloud's
        raised = points + np.float32(bottom)
        out, boxes = crop_to_extents(model, decoder, raised, use, rng, surfaces=(table,))
        assert boxes[0, 0, 2] == pytest.approx(raised[0, :, 2].min() - 0.02, abs=1e-5)
        assert (out[0, :, 2].min() < raised[0, :, 2].min() - 0.01) == filled


def test_crop_cuts_a_support_surface_to_its_map_box() -> None:
    """A dilated shelf's cloud that took in the table below: cut to the board; a movable
    object's cloud and a segment the map does not know are left alone."""
    rng = np.random.default_rng(0)
    board = MapBox("shelf_low", "shelf", (0.0, 0.0, 0.28), (0.18, 0.28, 0.02))
    scene_map = SceneMap((board, MapBox("bin_1", "bin", (0.5, 0.0, 0.05), (0.3, 0.3, 0.1))))
    shelf = rng.uniform((-0.09, -0.14, 0.27), (0.09, 0.14, 0.29), (128, 3))
    shelf[:40, 2] = rng.uniform(0.0, 0.2, 40)  # the table and the wall below the board
    points = np.stack([shelf, shelf, shelf, shelf]).astype(np.float32)
    names = ("shelf_low", "cup_1", "bin_1", "other")
    cut = crop_to_map(points, np.array([True, False, True, True]), names, scene_map, rng)
    assert cut[0, :, 2].min() >= 0.27 - MAP_MARGIN
    assert len(np.unique(cut[0], axis=0)) <= 88
    np.testing.assert_array_equal(cut[1:], points[1:])


def test_crop_gives_an_eroded_shelf_board_its_top_face_from_the_map() -> None:
    """A board's cloud that an eroded mask left as a patch of its top (under SHOWN_SHARE of the
    board) becomes the board's top face from the map; a table's patch is only cut."""
    rng = np.random.default_rng(0)
    board = MapBox("shelf_low", "shelf", (0.0, 0.0, 0.28), (0.18, 0.28, 0.02))
    table = MapBox("table", "table", (0.0, 0.0, -0.025), (3.0, 3.0, 0.05))
    scene_map = SceneMap((board, table))
    patch = rng.uniform((-0.03, -0.05, 0.289), (0.03, 0.05, 0.29), (2, 128, 3)).astype(np.float32)
    patch[1, :, 2] = 0.0
    cut = crop_to_map(patch, np.array([True, True]), ("shelf_low", "table"), scene_map, rng)
    np.testing.assert_allclose(cut[0, :, 2], board.top)
    low, high = board.footprint()
    assert (cut[0, :, :2].min(0) < low + 0.01).all() and (cut[0, :, :2].max(0) > high - 0.01).all()
    np.testing.assert_array_equal(cut[1], patch[1])
    # a board's cloud that covers most of it is kept as seen
    seen = rng.uniform((-0.085, -0.13, 0.289), (0.085, 0.13, 0.29), (1, 128, 3)).astype(np.float32)
    np.testing.assert_array_equal(
        crop_to_map(seen, np.array([True]), ("shelf_low",), scene_map, rng), seen
    )


@pytest.mark.sim
def test_crop_brings_a_dilated_scene_closer_to_the_objects_boxes() -> None:
    """packing-4-0 at mask kernel 10: the detected movable clouds' boxes, cut (the dilated
    masks') or stretched (the eroded masks') to the decoder's boxes, lie nearer the simulator's
    exact ones than the clouds the masks give (mean corner error measured 0.4 cm against 2.9;
    1.8 when the eroded clouds were left as they are)."""
    problem, scene = load_planning_problem(PACKING), load_problem_scene(PACKING)
    errors = {}
    for extents in ("learned", "crop"):
        planner = Planner(PlannerConfig(extents=extents, mask_kernel=10), ROOT / "learned_models")
        with SimRobot(scene) as robot:
            observation = robot.observe()
            detection = planner.detect(problem, observation, seed=0)
            movable = [n for n, t in problem.task.objects().items() if t == "movable"]
            low, high = robot.world.aabbs(tuple(movable))
        rows = [detection.names.index(n) for n in movable]
        points = detection.scene.points[0, rows].numpy()
        corners = np.concatenate([points.min(1) - low, points.max(1) - high], -1)
        errors[extents] = float(np.abs(corners).mean())
    assert errors["crop"] < 0.3 * errors["learned"]
