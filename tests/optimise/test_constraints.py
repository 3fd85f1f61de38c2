"""Constraint rejection and goal scoring (`optimise.evaluate`) on crafted clouds and relations.

The scene is built by hand (box-shaped clouds with known extents) and the relations by a model
stub whose decoder returns fixed probabilities. With the `commanded` rollout the placed object
goes exactly where it is commanded and the relations stay those of the first observation, so
every expected verdict below follows from the numbers in this file.

    table  x [-0.5, 0.5]   y [-0.5, 0.3]  top z 0.00   (free region: y [-0.4, 0.0], in front
    shelf  x [-0.3, 0.3]   y [ 0.0, 0.3]  top z 0.30    of the smaller shelf above its back)
    box_1  0.06 cube at (0.3, -0.3) on the table         (the object we place)
    box_2  0.06 cube at (0.0, -0.2) on the table
    cup_1  0.05 x 0.05 x 0.08 at (0.0, 0.15) on the shelf
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np
import pytest
import torch
from torch import Tensor

from p2p_tamp.detect.detector import Detection
from p2p_tamp.model.config import ModelConfig
from p2p_tamp.model.decoders import Relations
from p2p_tamp.model.interpenetration import InterpenetrationConfig, InterpenetrationDecoder
from p2p_tamp.model.rd_model import RDModel
from p2p_tamp.optimise.cem import ROOM_CAP, ranking
from p2p_tamp.optimise.evaluate import (
    CONSTRAINTS,
    SURFACE_TOLERANCE,
    Evaluation,
    evaluate,
    scored_goal,
)
from p2p_tamp.optimise.problem import (
    CLEARANCE,
    EDGE_MARGIN,
    FRONT_STRIP,
    OptimisationProblem,
    build_problem,
    free_region,
)
from p2p_tamp.rollout.strategies import STRATEGIES, RolloutResult, commanded_rollout
from p2p_tamp.symbolic.bindings import ParameterSpec, PrimitiveStep
from p2p_tamp.symbolic.facts import FactThresholds, RelationArrays
from p2p_tamp.symbolic.records import Fact
from p2p_tamp.translate import SceneTensors
from p2p_tamp.vocabulary import (
    FEASIBILITY_PREDICATES,
    MAX_PARAMETERS,
    POINTS_PER_OBJECT,
    SPATIAL_PREDICATES,
    UNARY_PREDICATES,
)

NAMES = ("box_1", "box_2", "cup_1", "shelf", "table")
MOVABLE = np.array([True, True, True, False, False])
BOXES = {  # name: (low corner, high corner), world frame, metres
    "box_1": ((0.27, -0.33, 0.00), (0.33, -0.27, 0.06)),
    "box_2": ((-0.03, -0.23, 0.00), (0.03, -0.17, 0.06)),
    "cup_1": ((-0.025, 0.125, 0.30), (0.025, 0.175, 0.38)),
    "shelf": ((-0.3, 0.0, 0.28), (0.3, 0.3, 0.30)),
    "table": ((-0.5, -0.5, -0.02), (0.5, 0.3, 0.00)),
}
XY = (
    ParameterSpec("x", -0.25, 0.25, "m", "target"),
    ParameterSpec("y", -0.25, 0.25, "m", "target"),
)
THRESHOLDS = FactThresholds.exact()  # every relation holds above 0.5


def box_cloud(low: Sequence[float], high: Sequence[float], seed: int) -> np.ndarray:
    """(128, 3) points in the box, its 8 corners included, so the cloud's box is exactly it."""
    lo, hi = np.asarray(low), np.asarray(high)
    corners = np.array([[(lo, hi)[b >> i & 1][i] for i in range(3)] for b in range(8)])
    inside = np.random.default_rng(seed).uniform(lo, hi, size=(POINTS_PER_OBJECT - 8, 3))
    return np.concatenate([corners, inside]).astype(np.float32)


def blank_relations() -> RelationArrays:
    m = len(NAMES)
    unary = np.zeros((m, len(UNARY_PREDICATES)), np.float32)
    unary[:, UNARY_PREDICATES.index("movable")] = MOVABLE
    return RelationArrays(
        NAMES,
        unary,
        np.zeros((m, m, len(SPATIAL_PREDICATES)), np.float32),
        np.zeros((m, m, len(FEASIBILITY_PREDICATES)), np.float32),
    )


def set_relation(relations: RelationArrays, name: str, a: str, b: str, p: float) -> None:
    i, j = NAMES.index(a), NAMES.index(b)
    if name in SPATIAL_PREDICATES:
        relations.spatial[i, j, SPATIAL_PREDICATES.index(name)] = p
    else:
        relations.feasibility[i, j, FEASIBILITY_PREDICATES.index(name)] = p


class FixedRelationsModel(RDModel):
    """A small RDModel whose relation decoder always answers `relations` (for every candidate)."""

    def __init__(self, relations: RelationArrays) -> None:
        super().__init__(ModelConfig.small(), "delta")
        self.fixed = relations

    def decode(self, z: Tensor) -> Relations:
        k = z.shape[0]

        def rows(array: np.ndarray) -> Tensor:
            return torch.as_tensor(array).unsqueeze(0).expand(k, *array.shape)

        return Relations(
            rows(self.fixed.unary), rows(self.fixed.spatial), rows(self.fixed.feasibility)
        )


def make_detection(
    model: RDModel, relations: RelationArrays, present: Sequence[bool] | None = None
) -> Detection:
    points = np.stack([box_cloud(*BOXES[n], seed=i) for i, n in enumerate(NAMES)])
    scene = SceneTensors.from_clouds(
        NAMES, points, None if present is None else np.asarray(present, bool)
    )
    features = torch.zeros(1, len(NAMES), model.config.feature_dim)
    return Detection(scene, features, relations, (), 0.0)


def place(obj: str, target: str) -> PrimitiveStep:
    return PrimitiveStep("pick_and_place", obj, target, XY, ())


def problem_for(
    steps: Sequence[PrimitiveStep],
    relations: RelationArrays | None = None,
    goal: Sequence[Fact] = (),
    present: Sequence[bool] | None = None,
) -> tuple[RDModel, OptimisationProblem]:
    relations = blank_relations() if relations is None else relations
    model = FixedRelationsModel(relations)
    detection = make_detection(model, relations, present)
    return model, build_problem(
        detection, steps, goal, THRESHOLDS, MOVABLE, {"bin_1": (-0.6, -0.4, 0.1)}, {}
    )


def run(
    model: RDModel, problem: OptimisationProblem, placements: Sequence[Sequence[Sequence[float]]]
) -> Evaluation:
    """Evaluate K candidates: placements[k][t] = the world-frame (x, y) of step t."""
    params = torch.zeros(len(placements), problem.horizon, MAX_PARAMETERS)
    params[..., :2] = torch.tensor(placements, dtype=torch.float32)
    return evaluate(model, "commanded", problem, params)


def verdicts(evaluation: Evaluation, step: int = 0) -> dict[str, list[bool]]:
    out = {c: evaluation.violations[c][:, step].tolist() for c in CONSTRAINTS}
    out["feasible"] = evaluation.feasible.tolist()
    return out


# ----------------------------------------------------------------------------- collision, off-surface
def test_placements_on_the_table() -> None:
    model, problem = problem_for([place("box_1", "table")])
    candidates = {
        "free space": (-0.3, -0.3),
        "overlapping box_2": (0.02, -0.2),
        "beside box_2 with a 1 cm gap": (0.07, -0.2),
        "under the shelf (table region is cut there)": (-0.2, 0.15),
        "0.5 cm over the edge (within tolerance)": (0.475, -0.3),
        "2 cm over the edge": (0.49, -0.3),
    }
    result = verdicts(run(model, problem, [[xy] for xy in candidates.values()]))
    assert result == {
        "blocked": [False] * 6,
        "collision": [False, True, False, False, False, False],
        "interpenetration": [False] * 6,  # the learned checker is not asked by default
        "off-surface": [False, False, False, True, False, True],
        "feasible": [True, False, True, False, True, False],
    }, dict(zip(candidates, zip(*result.values(), strict=True), strict=True))
    assert pytest.approx(0.01) == SURFACE_TOLERANCE  # the edge cases above assume it


def test_a_larger_clearance_rejects_a_placement_the_default_keeps() -> None:
    """The 1 cm gap beside box_2 passes the default 4 mm clearance and fails a 1.5 cm one."""
    model, problem = problem_for([place("box_1", "table")])
    beside = [[(0.07, -0.2)]]
    assert problem.clearance == CLEARANCE
    assert verdicts(run(model, problem, beside))["collision"] == [False]
    wide = replace(problem, clearance=0.015)
    assert verdicts(run(model, wide, beside))["collision"] == [True]


def test_the_margin_is_the_room_the_placements_leave() -> None:
    """In free space box_1's nearest limit is the region's front edge (y −0.4: 7 cm); beside
    box_2 it is box_2 (1 cm); no placement leaves unlimited room."""
    model, problem = problem_for([place("box_1", "table")])
    margin = run(model, problem, [[(-0.3, -0.3)], [(0.07, -0.2)]]).margin
    assert margin.tolist() == pytest.approx([0.07, 0.01], abs=1e-4)
    model, problem = problem_for([PrimitiveStep("pick_and_toss", "box_1", "bin_1", XY, ())])
    assert run(model, problem, [[(-0.6, -0.4)]]).margin.tolist() == [float("inf")]
    # the learned checker alone measures it only when asked (CemConfig.room)
    model, problem = problem_for([place("box_1", "table")])
    learned = replace(problem, checker="learned", interpenetration=BoxOverlap())
    params = torch.zeros(1, 1, MAX_PARAMETERS)
    params[0, 0, :2] = torch.tensor([0.07, -0.2])
    assert evaluate(model, "commanded", learned, params).margin.tolist() == [float("inf")]
    assert evaluate(model, "commanded", learned, params, room=True).margin.tolist() == (
        pytest.approx([0.01], abs=1e-4)
    )


def test_preferring_room_ranks_the_roomier_of_two_passing_candidates_first() -> None:
    """With room_above = ε_s, candidates passing it rank by room (up to ROOM_CAP), above the
    feasible ones below it; without, by score alone."""
    model, problem = problem_for([place("box_1", "table")])
    evaluation = run(model, problem, [[(-0.3, -0.3)], [(0.07, -0.2)], [(-0.2, -0.3)]])
    scored = replace(evaluation, score=torch.tensor([0.95, 0.99, 0.5]))
    assert ranking(scored).argsort(descending=True).tolist() == [1, 0, 2]
    by_room = ranking(scored, room_above=0.9)
    assert by_room.argsort(descending=True).tolist() == [0, 1, 2]
    expected = [0.9 + min(0.07, ROOM_CAP), 0.9 + 0.01, 0.5]
    assert by_room.tolist() == pytest.approx(expected, abs=1e-4)


class BoxOverlap(InterpenetrationDecoder):
    """An interpenetration decoder that answers from the pair's boxes alone: certain where the
    placed object's box overlaps the other's on every axis, else certain not."""

    def __init__(self) -> None:
        super().__init__(InterpenetrationConfig(ModelConfig.small().latent_dim))

    def forward(self, z_a: Tensor, z_b: Tensor, geometry: Tensor) -> Tensor:
        overlap = (geometry[..., -3:] < 0).all(-1)  # pair_geometry's gaps along each axis
        return torch.where(overlap, 10.0, -10.0)


@pytest.mark.parametrize("checker", ["geometric", "learned", "both"])
def test_the_learned_checker_reads_the_interpenetration_decoder_after_the_step(
    checker: str,
) -> None:
    """box_1 placed onto box_2 (and, in the second candidate, beside it with 1 cm to spare):
    the decoder's verdict after the step is the learned checker's; the target (the table) and
    the object itself never count."""
    model, problem = problem_for([place("box_1", "table")])
    problem = replace(problem, checker=checker, interpenetration=BoxOverlap())
    result = verdicts(run(model, problem, [[(0.02, -0.2)], [(0.07, -0.2)], [(-0.3, -0.3)]]))
    geometric, learned = checker in ("geometric", "both"), checker in ("learned", "both")
    assert result["collision"] == [geometric, False, False]
    assert result["interpenetration"] == [learned, False, False]
    assert result["feasible"] == [False, True, True]
    # each step is judged after it: box_2 then placed where box_1 went collides, box_1 first not
    two = replace(problem_for([place("box_1", "table"), place("box_2", "table")])[1],
                  checker=checker, interpenetration=BoxOverlap())  # fmt: skip
    evaluation = run(model, two, [[(-0.3, -0.3), (-0.3, -0.28)]])
    assert evaluation.violations["interpenetration"][0].tolist() == [False, learned]


def test_the_learned_checker_needs_its_decoder_and_the_rollouts_latents(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """No decoder: refused when the problem is built and when it is evaluated. A rollout
    strategy (a plugin's) that gives its check no latents: refused, naming it."""
    model, problem = problem_for([place("box_1", "table")])
    with pytest.raises(ValueError, match="interpenetration decoder"):
        run(model, replace(problem, checker="learned"), [[(0.0, -0.3)]])
    with pytest.raises(ValueError, match="'both' needs the checkpoint's interpenetration"):
        build_problem(problem.detection, [place("box_1", "table")], [], THRESHOLDS, MOVABLE,
                      {}, {}, checker="both")  # fmt: skip

    def without_latents(*args: Any) -> RolloutResult:
        """The commanded rollout, whose check is called as a plugin's might: four arguments."""
        *head, check = args
        four: Any = commanded_rollout
        return four(*head, lambda t, rows, rel, moved, z=None: check(t, rows, rel, moved))

    monkeypatch.setitem(STRATEGIES._entries, "no-latents", without_latents)
    learned = replace(problem, checker="learned", interpenetration=BoxOverlap())
    params = torch.zeros(1, 1, MAX_PARAMETERS)
    with pytest.raises(ValueError, match="'no-latents' gives its check no latents"):
        evaluate(model, "no-latents", learned, params)


def test_placements_on_the_shelf_are_checked_at_the_shelf_height() -> None:
    """On the shelf box_1 is lifted to z [0.30, 0.36]: it collides with cup_1 there, and never
    with box_2 on the table below, whatever the xy."""
    model, problem = problem_for([place("box_1", "shelf")])
    result = verdicts(run(model, problem, [[(0.0, 0.15)], [(-0.2, 0.15)], [(0.0, 0.03)]]))
    assert result["collision"] == [True, False, False]
    assert result["off-surface"] == [False, False, False]
    # box_2's xy is off the shelf (y < 0): off-surface, but no collision with box_2 below it
    below = verdicts(run(model, problem, [[(0.0, -0.2)]]))
    assert below["collision"] == [False] and below["off-surface"] == [True]


def test_hidden_and_carried_objects_do_not_collide() -> None:
    # cup_1 absent from the observation: nothing to collide with on the shelf
    present = [name != "cup_1" for name in NAMES]
    model, problem = problem_for([place("box_1", "shelf")], present=present)
    assert verdicts(run(model, problem, [[(0.0, 0.15)]]))["collision"] == [False]
    # cup_1 inside box_1 travels with it, so placing box_1 over cup_1's box is no collision
    relations = blank_relations()
    set_relation(relations, "inside", "cup_1", "box_1", 0.9)
    model, problem = problem_for([place("box_1", "shelf")], relations)
    assert verdicts(run(model, problem, [[(0.0, 0.15)]]))["collision"] == [False]


def test_later_steps_see_earlier_placements() -> None:
    # box_2 goes to free space first; box_1 may then take box_2's old spot, and collides
    # with box_2 at its new one
    model, problem = problem_for([place("box_2", "table"), place("box_1", "table")])
    evaluation = run(model, problem, [[(-0.3, -0.3), (0.0, -0.2)], [(-0.3, -0.3), (-0.3, -0.3)]])
    assert verdicts(evaluation, 0)["collision"] == [False, False]
    assert verdicts(evaluation, 1)["collision"] == [False, True]
    assert evaluation.feasible.tolist() == [True, False]


# ----------------------------------------------------------------------------- blocked
@pytest.mark.parametrize(
    ("relation", "blocker", "p", "blocked"),
    [
        ("blocking_behind", "box_2", 0.9, True),
        ("blocking_inside", "cup_1", 0.6, True),
        ("blocking_behind", "box_2", 0.4, False),  # below the threshold
        ("blocking_behind", "shelf", 0.9, False),  # only movable objects block
        ("blocking_behind", "box_1", 0.9, False),  # an object does not block itself
    ],
)
def test_blocked(relation: str, blocker: str, p: float, blocked: bool) -> None:
    relations = blank_relations()
    set_relation(relations, relation, blocker, "box_1", p)  # blocker blocks box_1
    model, problem = problem_for([place("box_1", "table")], relations)
    result = verdicts(run(model, problem, [[(-0.3, -0.3)], [(0.02, -0.2)]]))
    assert result["blocked"] == [blocked, blocked]
    assert result["feasible"] == [not blocked, False]


def test_blocked_is_checked_for_the_object_each_step_manipulates() -> None:
    relations = blank_relations()
    set_relation(relations, "blocking_behind", "cup_1", "box_1", 0.9)  # cup_1 blocks box_1 only
    model, problem = problem_for([place("box_2", "table"), place("box_1", "table")], relations)
    evaluation = run(model, problem, [[(-0.3, -0.3), (-0.2, -0.4)]])
    assert evaluation.violations["blocked"].tolist() == [[False, True]]
    # blocking of box_2 by box_1 would not matter to a step that moves box_1 first
    relations = blank_relations()
    set_relation(relations, "blocking_behind", "box_1", "box_2", 0.9)
    model, problem = problem_for([place("box_1", "table")], relations)
    assert verdicts(run(model, problem, [[(-0.3, -0.3)]]))["blocked"] == [False]


# ----------------------------------------------------------------------------- goal score
def test_goal_score_is_the_product_of_the_goal_facts_probabilities() -> None:
    relations = blank_relations()
    probabilities = {
        ("above", "box_1", "shelf"): 0.9,
        ("contact", "box_1", "shelf"): 0.8,
        ("above", "box_2", "table"): 0.7,
        ("contact", "box_2", "table"): 0.6,
        ("blocking_behind", "box_2", "cup_1"): 0.3,
        ("blocking_inside", "box_2", "cup_1"): 0.2,
    }
    for (name, a, b), p in probabilities.items():
        set_relation(relations, name, a, b, p)
    goal = [
        Fact("on", ("box_1", "shelf")),  # above × contact = 0.72
        Fact("on", ("box_2", "table")),  # 0.42
        Fact("blocking", ("box_2", "cup_1")),  # 1 − (1 − 0.3)(1 − 0.2) = 0.44
        Fact("inside", ("box_1", "bin_1")),  # bin_1 is not observed: not scored
        Fact("holding", ("box_1",)),  # not a relation the model decodes: not scored
    ]
    model, problem = problem_for([place("box_1", "shelf")], relations, goal)
    scored, unscored = scored_goal(problem)
    assert [fact for fact, _ in scored] == goal[:3]
    assert scored[0][1] == (0, 3)  # slot indices of the arguments
    assert unscored == goal[3:]
    evaluation = run(model, problem, [[(-0.2, 0.15)], [(0.0, 0.15)], [(0.2, 0.2)]])
    expected = 0.9 * 0.8 * 0.7 * 0.6 * (1 - 0.7 * 0.8)
    np.testing.assert_allclose(evaluation.score.numpy(), [expected] * 3, rtol=1e-5)
    # the score does not depend on feasibility: the second candidate collides with cup_1
    assert evaluation.feasible.tolist() == [True, False, True]


def test_goal_facts_on_hidden_objects_are_not_scored() -> None:
    relations = blank_relations()
    set_relation(relations, "above", "cup_1", "table", 0.5)
    set_relation(relations, "contact", "cup_1", "table", 0.5)
    present = [name != "cup_1" for name in NAMES]
    goal = [Fact("on", ("cup_1", "table"))]
    model, problem = problem_for([place("box_1", "table")], relations, goal, present)
    assert scored_goal(problem) == ([], goal)
    assert run(model, problem, [[(-0.3, -0.3)]]).score.tolist() == [1.0]


def test_no_goal_facts_score_one_and_an_unmet_goal_scores_zero() -> None:
    model, problem = problem_for([place("box_1", "table")])
    assert run(model, problem, [[(-0.3, -0.3)]]).score.tolist() == [1.0]
    model, problem = problem_for([place("box_1", "table")], goal=[Fact("on", ("box_1", "shelf"))])
    assert run(model, problem, [[(-0.3, -0.3)]]).score.tolist() == [0.0]


# ----------------------------------------------------------------------------- free_region, bounds
def _boxes(*names: str) -> tuple[np.ndarray, np.ndarray]:
    return np.array([BOXES[n][0] for n in names]), np.array([BOXES[n][1] for n in names])


def test_free_region_of_a_table_under_a_smaller_shelf_is_cut_to_the_camera_side() -> None:
    low, high = _boxes("table", "shelf")
    region = free_region(("table", "shelf"), low, high, "table", np.array([True, True]))
    # y up to the shelf's front edge (0.0), and at most FRONT_STRIP deep in front of it
    np.testing.assert_allclose(region.low, [-0.5, max(-0.5, 0.0 - FRONT_STRIP)])
    np.testing.assert_allclose(region.high, [0.5, 0.0])
    assert region.top == pytest.approx(0.0)
    # a deep table: the strip in front of the shelf, not the whole front part
    deep_low = low.copy()
    deep_low[0, 1] = -2.0
    region = free_region(("table", "shelf"), deep_low, high, "table", np.array([True, True]))
    np.testing.assert_allclose(region.low, [-0.5, -FRONT_STRIP])
    np.testing.assert_allclose(region.high, [0.5, 0.0])
    assert 0.2 <= FRONT_STRIP <= 1.0  # within the robot's reach, deeper than an object
    # the shelf itself: nothing above it, whole
    region = free_region(("table", "shelf"), low, high, "shelf", np.array([True, True]))
    np.testing.assert_allclose(region.low, [-0.3, 0.0])
    np.testing.assert_allclose(region.high, [0.3, 0.3])
    assert region.top == pytest.approx(0.30)
    # a segment that is not a surface (surfaces mask) cuts nothing
    region = free_region(("table", "shelf"), low, high, "table", np.array([True, False]))
    np.testing.assert_allclose(region.high, [0.5, 0.3])


def test_free_region_of_a_shelf_under_a_same_footprint_shelf_is_whole() -> None:
    names = ("shelf_low", "shelf_high")
    low = np.array([[-0.3, -0.15, 0.28], [-0.3, -0.15, 0.53]])
    high = np.array([[0.3, 0.15, 0.30], [0.3, 0.15, 0.55]])
    region = free_region(names, low, high, "shelf_low", np.array([True, True]))
    np.testing.assert_allclose(region.low, [-0.3, -0.15])
    np.testing.assert_allclose(region.high, [0.3, 0.15])
    # the same holds when the clouds of the two shelves differ by a few centimetres
    shrunk_low, shrunk_high = low.copy(), high.copy()
    shrunk_low[1, :2] += 0.03
    shrunk_high[1, :2] -= 0.03
    region = free_region(names, shrunk_low, shrunk_high, "shelf_low", np.array([True, True]))
    np.testing.assert_allclose(region.high, [0.3, 0.15])
    # a surface elsewhere above (no xy overlap) does not cut either
    far_low, far_high = low.copy(), high.copy()
    far_low[1, 0], far_high[1, 0] = 1.0, 1.2
    region = free_region(names, far_low, far_high, "shelf_low", np.array([True, True]))
    np.testing.assert_allclose(region.high, [0.3, 0.15])


def test_build_problem_bounds_stay_inside_the_free_region() -> None:
    _, problem = problem_for([place("box_1", "table"), place("box_1", "shelf")])
    table, shelf = problem.steps
    half = 0.03 + EDGE_MARGIN  # box_1's half footprint plus the margin
    # table region x [-0.5, 0.5], y [front, 0.0]: centre ± 0.25 (bindings), clipped to the
    # region shrunk by `half`
    front = max(-0.5, -FRONT_STRIP)
    centre_y = front / 2
    np.testing.assert_allclose(
        table.low[:2], [-0.25, max(centre_y - 0.25, front + half)], atol=1e-6
    )
    np.testing.assert_allclose(table.high[:2], [0.25, min(centre_y + 0.25, 0.0 - half)], atol=1e-6)
    assert table.dims == 2 and table.region is not None and table.region.top == pytest.approx(0)
    # shelf region x [-0.3, 0.3], y [0.0, 0.3]
    np.testing.assert_allclose(shelf.low[:2], [-0.25, 0.0 + half], atol=1e-6)
    np.testing.assert_allclose(shelf.high[:2], [0.25, 0.3 - half], atol=1e-6)


def test_build_problem_for_the_bin_and_unknown_targets() -> None:
    toss = PrimitiveStep("pick_and_toss", "box_1", "bin_1", XY, ())
    _, problem = problem_for([toss])
    (step,) = problem.steps
    assert step.region is None  # not observed: centred on the map's bin, no surface check
    np.testing.assert_allclose(step.low[:2], [-0.85, -0.65], atol=1e-6)
    np.testing.assert_allclose(step.high[:2], [-0.35, -0.15], atol=1e-6)
    with pytest.raises(ValueError, match="target 'bin_9' is neither observed nor known"):
        problem_for([PrimitiveStep("pick_and_toss", "box_1", "bin_9", XY, ())])


def test_bounds_of_a_region_narrower_than_the_object_are_its_centre() -> None:
    relations = blank_relations()
    model = FixedRelationsModel(relations)
    detection = make_detection(model, relations)
    points = detection.scene.points.clone()
    shelf = NAMES.index("shelf")
    # squeeze the shelf to 4 cm x 30 cm: narrower than box_1 (6 cm) in x
    points[0, shelf, :, 0] = points[0, shelf, :, 0] * (0.02 / 0.3)
    narrow = replace(detection, scene=replace(detection.scene, points=points))
    problem = build_problem(narrow, [place("box_1", "shelf")], (), THRESHOLDS, MOVABLE, {}, {})
    (step,) = problem.steps
    assert step.low[0] == pytest.approx(0.0, abs=1e-6)
    assert step.high[0] == pytest.approx(0.0, abs=1e-6)
