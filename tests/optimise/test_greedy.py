"""The greedy baseline's python-fcl collision check on the observed clouds (packing-2-0: mug_1
and cylinder_1 from the table onto shelf_low)."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
import torch
from scipy.spatial import QhullError

from p2p_tamp.data.problems import load_problem_scene
from p2p_tamp.optimise.cem import OptimiseStatus
from p2p_tamp.optimise.greedy import _cloud_hulls, _collides, greedy
from p2p_tamp.optimise.problem import CLEARANCE, OptimisationProblem
from p2p_tamp.planner.plan import Planner, PlannerConfig
from p2p_tamp.planner.problem import load_planning_problem
from p2p_tamp.sim.robot import SimRobot
from p2p_tamp.symbolic.records import GroundAction, Skeleton
from tests.conftest import PROBLEMS

PACKING = PROBLEMS / "test" / "packing" / "packing-2-0.pddl"


@pytest.fixture(scope="module")
def setup() -> Iterator[tuple[Planner, OptimisationProblem]]:
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    planner = Planner(PlannerConfig(method="greedy"), PROBLEMS.parent / "learned_models")
    problem = load_planning_problem(PACKING)
    with SimRobot(load_problem_scene(PACKING)) as robot:
        observation = robot.observe()
    detection = planner.detect(problem, observation, seed=0)
    skeleton = Skeleton(
        tuple(
            GroundAction(name, (obj, surface))
            for obj in ("mug_1", "cylinder_1")
            for name, surface in (("pick", "table"), ("place", "shelf_low"))
        )
    )
    optimisation = planner.optimisation_problem(
        problem,
        detection,
        observation.scene_map,
        problem.bindings.to_primitives(skeleton),
        sorted(problem.task.goal().facts),
    )
    yield planner, optimisation
    torch.set_num_threads(threads)


@pytest.mark.sim
def test_hulls_collide_where_the_clouds_meet(setup: tuple[Planner, OptimisationProblem]) -> None:
    _, problem = setup
    names = problem.detection.names
    mug, cylinder = names.index("mug_1"), names.index("cylinder_1")
    hulls = _cloud_hulls(problem)
    assert set(hulls) == {mug, cylinder}  # movable objects only: no shelves, no table
    offsets = {i: np.zeros(3) for i in hulls}
    onto = hulls[mug][1] - hulls[cylinder][1]  # the cylinder moved onto the mug's centre
    assert _collides(hulls, offsets, cylinder, onto, CLEARANCE)
    assert not _collides(hulls, offsets, cylinder, onto + np.array([0.5, 0.0, 0.0]), CLEARANCE)
    # where the plan so far has put the mug counts, not where it was observed
    offsets[mug] = np.array([0.5, 0.0, 0.0])
    assert not _collides(hulls, offsets, cylinder, onto, CLEARANCE)


@pytest.mark.sim
def test_greedy_places_both_apart_and_counts_rejections(
    setup: tuple[Planner, OptimisationProblem],
) -> None:
    planner, problem = setup
    model = planner.checkpoint.model
    result = greedy(model, problem, 64, torch.Generator().manual_seed(0))
    assert result.status is OptimiseStatus.SOLVED and result.feasible
    assert set(result.rejections) == {"blocked", "collision", "interpenetration", "off-surface"}
    (x1, y1), (x2, y2) = result.params[0, :2], result.params[1, :2]
    assert np.hypot(x1 - x2, y1 - y2) > 0.04  # two objects 4–9 cm across do not share a spot
    again = greedy(model, problem, 64, torch.Generator().manual_seed(0))
    np.testing.assert_array_equal(result.params, again.params)


def test_a_flat_cloud_still_gets_a_hull() -> None:
    """A thin object seen edge on can leave a cloud of two repeated points (packing-6-17: greedy
    raised qhull's "initial simplex is flat"): its hull is joggled solid, and it collides."""
    from p2p_tamp.convex import convex_geometry, convex_hull

    cloud = np.array([[6.4e-05, -3.0e-4, -3.3e-3], [-5.1e-05, 2.4e-4, 2.7e-3]] * 64)
    with pytest.raises(QhullError):  # a mesh file's hull stays strict: a flat mesh is an error
        convex_hull(cloud)
    vertices, triangles = convex_hull(cloud, joggle=True)
    assert len(vertices) >= 4 and len(triangles) >= 4
    assert np.allclose(vertices.min(0), cloud.min(0), atol=1e-6)
    hulls = {
        0: (convex_geometry(vertices, triangles), np.zeros(3)),
        1: (convex_geometry(vertices, triangles), np.zeros(3)),
    }
    offsets = {0: np.zeros(3), 1: np.zeros(3)}
    assert _collides(hulls, offsets, 1, np.zeros(3), CLEARANCE)
    assert not _collides(hulls, offsets, 1, np.array([0.1, 0.0, 0.0]), CLEARANCE)
