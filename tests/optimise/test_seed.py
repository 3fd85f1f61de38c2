"""Footprint rectangles, the separating-axis gap and CEM's packing seed (`optimise.seed`).

Clouds are built by hand: the points of a box's two visible side faces (an L, as a partial view
gives) turned by a known yaw, so the right footprint is known exactly.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from p2p_tamp.optimise.cem import CemConfig, optimise
from p2p_tamp.optimise.evaluate import separation
from p2p_tamp.optimise.problem import CLEARANCE, footprints
from p2p_tamp.optimise.seed import packing_seed
from tests.optimise.test_constraints import (
    BOXES,
    NAMES,
    blank_relations,
    place,
    problem_for,
    run,
)


def l_cloud(size: tuple[float, float], yaw: float, centre: tuple[float, float]) -> torch.Tensor:
    """(128, 2) points on two adjacent faces of a size[0] x size[1] box turned by yaw."""
    a, b = size[0] / 2, size[1] / 2
    s = np.linspace(-1, 1, 64)
    face_1 = np.stack([a * s, np.full(64, -b)], -1)  # front face
    face_2 = np.stack([np.full(64, a), b * s], -1)  # right face
    local = np.concatenate([face_1, face_2])
    c, d = math.cos(yaw), math.sin(yaw)
    rotation = np.array([[c, -d], [d, c]])
    return torch.as_tensor(local @ rotation.T + np.asarray(centre), dtype=torch.float32)


@pytest.mark.parametrize("yaw_deg", [0.0, 20.0, 45.0, 70.0])
def test_footprint_of_a_turned_box_is_the_box(yaw_deg: float) -> None:
    size = (0.09, 0.05)
    cloud = l_cloud(size, math.radians(yaw_deg), (0.1, -0.2))
    centre, axes, half = footprints(cloud[None])
    # the half-extents of the box, whichever axis comes first (within the 5° search step)
    assert sorted(half[0].tolist()) == pytest.approx(sorted(s / 2 for s in size), abs=0.004)
    assert centre[0].tolist() == pytest.approx([0.1, -0.2], abs=0.004)
    assert torch.allclose(axes[0].T @ axes[0], torch.eye(2), atol=1e-5)  # orthonormal
    # the axis-aligned box of a turned box's cloud is larger than its footprint
    if yaw_deg == 45.0:
        aabb = (cloud.amax(0) - cloud.amin(0)).prod()
        assert float((2 * half[0]).prod()) == pytest.approx(size[0] * size[1], rel=0.05)
        assert float((2 * half[0]).prod()) < 0.75 * float(aabb)


def test_separation_of_rectangles() -> None:
    unit = torch.eye(2)
    turned = torch.tensor(
        [[math.cos(0.7854), -math.sin(0.7854)], [math.sin(0.7854), math.cos(0.7854)]]
    )
    half = torch.tensor([0.05, 0.05])
    centres_b = torch.tensor([[[0.2, 0.0], [0.09, 0.0], [0.0, 0.0], [0.2, 0.0]]])  # (1, 4, 2)
    axes_b = torch.stack([unit, unit, unit, turned])
    half_b = torch.stack([half, half, half, torch.tensor([0.1, 0.02])])
    gap = separation(torch.zeros(1, 2), unit, half, centres_b, axes_b, half_b)[0]
    # 10 cm apart along x: a gap of 0.2 - 0.05 - 0.05; 9 cm: overlap by 1 cm; concentric: -0.1
    assert gap[:3].tolist() == pytest.approx([0.1, -0.01, -0.1], abs=1e-6)
    # a 45° bar (half 0.1 x 0.02) at x = 0.2 reaches down to x = 0.2 - (0.1 + 0.02)·cos 45°
    assert float(gap[3]) == pytest.approx(0.2 - 0.12 * math.cos(math.pi / 4) - 0.05, abs=1e-4)


def test_seed_packs_two_placements_onto_the_shelf_apart() -> None:
    _, problem = problem_for([place("box_1", "shelf"), place("box_2", "shelf")])
    seed = packing_seed(problem)
    assert seed is not None
    params, has = seed
    assert has.tolist() == [True, True]
    for t in range(2):
        assert np.all(params[t] >= problem.steps[t].low) and np.all(
            params[t] <= problem.steps[t].high
        )
    # cup_1 stays on the shelf: the seed keeps both boxes clear of it and of each other
    model, _ = problem_for([place("box_1", "shelf")])
    evaluation = run(model, problem, [[params[0, :2].tolist(), params[1, :2].tolist()]])
    assert evaluation.feasible.tolist() == [True]
    assert float(evaluation.shortfall[0]) == 0.0
    # back-most first: the larger footprint goes first (equal cubes: box_1, the first), at the back
    region = problem.steps[0].region
    assert region is not None
    half = (BOXES["box_1"][1][1] - BOXES["box_1"][0][1]) / 2
    back = min(float(problem.steps[0].high[1]), float(region.high[1]) - half - 0.001)
    assert max(params[:, 1]) == pytest.approx(back, abs=0.0025)  # within one grid step
    assert CLEARANCE > 0


def test_no_seed_for_a_single_placement() -> None:
    _, problem = problem_for([place("box_1", "shelf")])
    assert packing_seed(problem) is None


def test_seeded_cem_is_reproducible_and_can_be_switched_off() -> None:
    relations = blank_relations()
    model, problem = problem_for([place("box_1", "shelf"), place("box_2", "shelf")], relations)
    config = CemConfig(samples=32, iterations=2, elites=4, hopeless=0.0)
    first = optimise(model, "commanded", problem, config, torch.Generator().manual_seed(3))
    again = optimise(model, "commanded", problem, config, torch.Generator().manual_seed(3))
    assert np.array_equal(first.params, again.params)
    assert first.feasible
    off = CemConfig(samples=32, iterations=2, elites=4, hopeless=0.0, seeded=0.0)
    plain = optimise(model, "commanded", problem, off, torch.Generator().manual_seed(3))
    assert not np.array_equal(first.params, plain.params)
    with pytest.raises(ValueError, match="seeded: must be in"):
        CemConfig(seeded=1.5)
    assert NAMES[0] == "box_1"
