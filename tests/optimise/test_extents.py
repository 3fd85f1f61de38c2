"""Where the optimiser's extents come from: the clouds' boxes, or the extent decoder's.

The scene of tests/optimise/test_constraints.py, with box_2's cloud grown as a dilated mask grows
it: 12 of its points lie 3–8 cm in front of it (−y, where box_1 is placed below).
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

from p2p_tamp.detect.detector import Detection
from p2p_tamp.model.extent import SCALE, ExtentConfig, ExtentDecoder
from p2p_tamp.optimise.evaluate import model_params
from p2p_tamp.optimise.problem import (
    box_extents,
    build_problem,
    cloud_extents,
    learned_extents,
    least_growth,
)
from p2p_tamp.translate import SceneTensors
from p2p_tamp.vocabulary import MAX_PARAMETERS
from tests.optimise.test_constraints import (
    BOXES,
    MOVABLE,
    NAMES,
    THRESHOLDS,
    FixedRelationsModel,
    blank_relations,
    box_cloud,
    place,
    run,
)

BOX_2 = NAMES.index("box_2")


def dilated_detection(model: FixedRelationsModel) -> Detection:
    points = np.stack([box_cloud(*BOXES[n], seed=i) for i, n in enumerate(NAMES)])
    rng = np.random.default_rng(0)
    points[BOX_2, :12, 1] = BOXES["box_2"][0][1] - rng.uniform(0.03, 0.08, 12)
    scene = SceneTensors.from_clouds(NAMES, points, None)
    features = torch.zeros(1, len(NAMES), model.config.feature_dim)
    return Detection(scene, features, model.fixed, (), 0.0)


def test_a_placement_beside_a_dilated_cloud_is_judged_by_the_extents_given() -> None:
    model = FixedRelationsModel(blank_relations())
    detection = dilated_detection(model)
    steps = [place("box_1", "table")]
    # box_1 (6 cm) 2 cm clear in front of box_2's true box: inside the stray points' reach
    spot = [[[0.0, BOXES["box_2"][0][1] - 0.05]]]
    by_cloud = build_problem(detection, steps, (), THRESHOLDS, MOVABLE, {}, {})
    assert bool(run(model, by_cloud, spot).violations["collision"][0, 0])
    low = torch.tensor([BOXES[n][0] for n in NAMES])
    high = torch.tensor([BOXES[n][1] for n in NAMES])
    true = box_extents(low, high)
    by_box = build_problem(detection, steps, (), THRESHOLDS, MOVABLE, {}, {}, extents=true)
    assert bool(run(model, by_box, spot).feasible[0])


def test_learned_extents_replace_the_movable_objects_boxes_only() -> None:
    model = FixedRelationsModel(blank_relations())
    detection = dilated_detection(model)
    decoder = ExtentDecoder(ExtentConfig(model.config.feature_dim))
    with torch.no_grad():
        decoder.net[-1].bias[3:].fill_(0.1)  # every half-extent 1 cm larger
    cloud = cloud_extents(detection.scene.points[0], detection.scene.mask[0])
    # the map knows the shelf's top 2 cm below its cloud's (a movable object's top stays)
    tops = {"shelf": BOXES["shelf"][1][2] - 0.02, "box_1": 5.0}
    learned = learned_extents(decoder, detection, MOVABLE, tops)
    grow = torch.as_tensor(MOVABLE)[:, None] * 0.1 * SCALE
    assert torch.allclose(learned.low, cloud.low - grow, atol=1e-6)
    shelf = NAMES.index("shelf")
    assert float(learned.high[shelf, 2]) == pytest.approx(tops["shelf"])
    learned.high[shelf, 2] = cloud.high[shelf, 2]
    assert torch.allclose(learned.high, cloud.high + grow, atol=1e-6)
    assert torch.equal(learned.axes, torch.eye(2).expand(len(NAMES), 2, 2))
    assert torch.allclose(learned.half, (learned.high - learned.low)[:, :2] / 2)


def test_the_model_is_told_the_displacement_the_robot_makes() -> None:
    """The robot puts an object's centre at (x, y); the model reads (x, y) against the cloud's
    box centre. With the true boxes as extents the dilated box_2's placement is moved by the
    gap between the two centres (its cloud reaches 3–8 cm further in −y), and nothing else is."""
    model = FixedRelationsModel(blank_relations())
    detection = dilated_detection(model)
    low = torch.tensor([BOXES[n][0] for n in NAMES])
    high = torch.tensor([BOXES[n][1] for n in NAMES])
    steps = [place("box_2", "table"), place("box_1", "table")]
    params = torch.zeros(3, 2, MAX_PARAMETERS)
    params[..., :2] = torch.tensor([0.1, -0.3])
    by_cloud = build_problem(detection, steps, (), THRESHOLDS, MOVABLE, {}, {})
    assert torch.equal(model_params(by_cloud, params), params)
    extents = box_extents(low, high)
    by_box = build_problem(detection, steps, (), THRESHOLDS, MOVABLE, {}, {}, extents=extents)
    shifted = model_params(by_box, params)
    points = detection.scene.points[0, BOX_2]
    gap = (points.amin(0) + points.amax(0))[1] / 2 - (low[BOX_2, 1] + high[BOX_2, 1]) / 2
    assert float(gap) < -0.01
    assert torch.allclose(shifted[:, 0, 1], params[:, 0, 1] + gap)
    assert torch.allclose(shifted[:, 0, 0], params[:, 0, 0], atol=1e-6)  # box_2's x: unchanged
    assert torch.allclose(shifted[:, 1], params[:, 1], atol=1e-6)  # box_1's cloud is exact


def turned_box_cloud(rng: np.random.Generator, ring: int) -> np.ndarray:
    """(128, 3): the two faces a camera in −y sees of a 6 × 3 × 5 cm box turned 45° about z at
    the origin, standing on z = 0, and `ring` of them replaced by table points around its base
    inside its axis-aligned box (what a dilated mask takes in there)."""
    turn = np.array([[1.0, -1.0], [1.0, 1.0]]) / np.sqrt(2.0)
    u = rng.uniform(-1.0, 1.0, 128)
    face = rng.random(128) < 0.5
    local = np.where(face[:, None], np.stack([u * 0.03, -np.full(128, 0.015)], 1),
                     np.stack([np.full(128, 0.03), u * 0.015], 1))  # fmt: skip
    points = np.concatenate([local @ turn.T, rng.uniform(0.0, 0.05, (128, 1))], 1)
    reach = np.abs(turn) @ np.array([0.03, 0.015])
    points[:ring, :2] = rng.uniform(-reach, reach, (ring, 2))
    points[:ring, 2] = rng.uniform(0.0, 0.004, ring)
    return points.astype(np.float32)


def test_a_turned_objects_footprint_leaves_out_the_table_at_its_base() -> None:
    """The rectangle comes from the points more than RIM above the box's bottom; with the
    table ring it would be nearly the axis-aligned box (32 cm² against the box's 18)."""
    rng = np.random.default_rng(0)
    model = FixedRelationsModel(blank_relations())
    points = np.stack([box_cloud(*BOXES[n], seed=i) for i, n in enumerate(NAMES)])
    points[BOX_2] = turned_box_cloud(rng, ring=30)
    scene = SceneTensors.from_clouds(NAMES, points, None)
    detection = Detection(scene, torch.zeros(1, len(NAMES), 8), model.fixed, (), 0.0)
    decoder = ExtentDecoder(ExtentConfig(8))  # reads each cloud's own box
    learned = learned_extents(decoder, detection, MOVABLE, {})
    cloud = cloud_extents(detection.scene.points[0], detection.scene.mask[0])
    area = float(4 * learned.half[BOX_2].prod()) * 1e4
    assert area == pytest.approx(18.0, rel=0.15)
    assert float(4 * cloud.half[BOX_2].prod()) * 1e4 > 28.0


@pytest.mark.parametrize("degrees", [0.0, 30.0, 45.0, 80.0])
def test_footprints_grow_by_the_least_area_that_reaches_the_box(degrees: float) -> None:
    """A rectangle whose axis-aligned halves fall short of the decoded box by 1 cm and 4 mm
    grows to reach it, by no more area than growing along |axes|ᵀ short does."""
    t = np.radians(degrees)
    reach = torch.tensor([[[abs(np.cos(t)), abs(np.sin(t))], [abs(np.sin(t)), abs(np.cos(t))]]])
    half, short = torch.tensor([[0.03, 0.02]]), torch.tensor([[0.01, 0.004]])
    growth = least_growth(reach.float(), half, short)
    assert bool((growth >= 0).all())
    assert bool(((reach.float() @ growth[..., None])[..., 0] >= short - 1e-6).all())
    fallback = (reach.float().transpose(1, 2) @ short[..., None])[..., 0]
    assert float((half + growth).prod()) <= float((half + fallback).prod()) + 1e-9
    if degrees == 45.0:  # one axis suffices
        assert float((half + growth).prod()) < float((half + fallback).prod()) - 1e-5
