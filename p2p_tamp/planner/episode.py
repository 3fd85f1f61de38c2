"""One planning episode: plan from the scene's point clouds, optionally execute in simulation,
open loop (the paper) or closed loop (re-observe after each primitive, replan on divergence).

Memory (the paper's occluded retrieval): an object that was seen and is hidden after an action
(shut in a drawer) keeps the cloud the rollout predicted for it, the initial cloud moved by the
predicted displacements through the executed actions, so a replan reasons about it instead of
forgetting it because the new observation cannot see it. `witness` builds such a memory from a
history of actions executed before planning starts (the lights going out after them).

A second view (`look_into`): when a partial plan's `open` shows nothing the scene's camera did
not already see (the target sits behind the walls of a drawer open all the way), the episode
looks once from above the drawer, like a wrist camera, and remembers what that view shows.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Final

import numpy as np
import torch

from p2p_tamp.detect.detector import Detection
from p2p_tamp.optimise.evaluate import evaluate
from p2p_tamp.optimise.registry import TrueState
from p2p_tamp.planner.execution import check, execute, run_step
from p2p_tamp.planner.plan import Planner
from p2p_tamp.planner.problem import PlanningProblem
from p2p_tamp.planner.records import ExecutionResult, PlanResult, PlanStatus, PlanStep, StepOutcome
from p2p_tamp.planner.robot import LookAt, Robot
from p2p_tamp.symbolic.bindings import PrimitiveStep
from p2p_tamp.symbolic.records import Fact
from p2p_tamp.vocabulary import MAX_PARAMETERS

#: Closed loop replans when an object's observed cloud ends farther than this from the
#: predicted one (m; `_divergence`).
REPLAN_DISTANCE: Final = 0.03
#: At most this many replans per episode.
MAX_REPLANS: Final = 4
#: The second view `look_into` takes: from this far (m) and this high (degrees above the
#: horizon) over an opened drawer, like a wrist camera held above it.
LOOK_DISTANCE: Final = 0.7
LOOK_ELEVATION: Final = 70.0


@dataclass(frozen=True)
class Episode:
    """The first plan, every replan after it, and the execution (None without execution)."""

    plan: PlanResult
    replans: tuple[PlanResult, ...]
    execution: ExecutionResult | None

    @property
    def success(self) -> bool:
        return self.plan.status is PlanStatus.SOLVED and (
            self.execution is None or self.execution.success
        )


def plan_now(
    planner: Planner,
    problem: PlanningProblem,
    robot: Robot,
    memory: Mapping[str, np.ndarray] | None = None,
    truth: Callable[[], TrueState] | None = None,
    known: frozenset[Fact] | None = None,
) -> PlanResult:
    """Plan from what `robot` observes now (and the facts no camera shows, `known`); `truth` is
    asked for the true state only when the method is privileged (the oracle)."""
    privileged = truth() if truth is not None and planner.optimiser.privileged else None
    return planner.plan(problem, robot.observe(), memory=memory, truth=privileged, known=known)


def run_episode(
    planner: Planner,
    problem: PlanningProblem,
    robot: Robot,
    *,
    execute_plan: bool = False,
    closed_loop: bool = False,
    memory: Mapping[str, np.ndarray] | None = None,
    truth: Callable[[], TrueState] | None = None,
) -> Episode:
    """Plan from `robot`'s observation (and execute there, changing it). A plan that stops
    before an object no cloud shows yet is continued after its last step from a new
    observation, open loop too. memory: clouds (P, 3) of objects the camera cannot see now (see
    `witness`); truth: the true state for a privileged method (`SimRobot.truth`)."""
    result = plan_now(planner, problem, robot, memory, truth)
    if not execute_plan or result.status is not PlanStatus.SOLVED:
        return Episode(result, (), None)
    if not closed_loop and result.complete:
        return Episode(result, (), execute(robot, problem, result))
    return _execute_observing(
        planner, problem, robot, result, closed_loop, dict(memory or {}), truth
    )


def witness(
    planner: Planner,
    problem: PlanningProblem,
    robot: Robot,
    history: Sequence[tuple[PrimitiveStep, tuple[float, ...]]],
) -> dict[str, np.ndarray]:
    """Execute `history` (steps with their world-frame values) on `robot`, observing before each,
    and return the memory of the objects hidden at the end: each one's cloud (P, 3) as last
    seen, moved by the model's predicted displacement of every step since."""
    memory: dict[str, np.ndarray] = {}
    for t, (step, values) in enumerate(history):
        observation = robot.observe()
        detection = planner.detect(problem, observation, planner.config.seed + t, memory)
        names, present = detection.names, detection.scene.mask[0].numpy()
        points = detection.scene.points[0].numpy()
        memory.update({n: points[i] for i, n in enumerate(names) if present[i]})
        one = planner.optimisation_problem(problem, detection, observation.scene_map, [step], [])
        params = torch.zeros(1, 1, MAX_PARAMETERS)
        params[0, 0, : len(values)] = torch.as_tensor(values)
        rollout = evaluate(planner.checkpoint.model, planner.method.rollout, one, params).rollout
        moved = rollout.displacements[0, 1].numpy()  # (M, 3)
        memory = {n: c + moved[names.index(n)] for n, c in memory.items()}
        robot.execute(PlanStep(step.primitive, step.object, step.target, values))
    final = planner.detect(problem, robot.observe(), planner.config.seed + len(history))
    shown = dict(zip(final.names, final.scene.mask[0].tolist(), strict=True))
    return {n: c for n, c in memory.items() if not shown.get(n, True)}


def predicted_clouds(result: PlanResult, steps_done: int) -> dict[str, np.ndarray]:
    """Each seen object's cloud (P, 3) as `result` predicts it after `steps_done` steps (objects
    the plan's observation did not show have no prediction)."""
    shift = result.predicted[steps_done - 1].displacements if steps_done else {}
    return {
        name: result.initial_points[i] + np.asarray(shift.get(name, (0.0, 0.0, 0.0)), np.float32)
        for i, name in enumerate(result.names)
        if result.present[i]
    }


def _execute_observing(
    planner: Planner,
    problem: PlanningProblem,
    robot: Robot,
    first: PlanResult,
    closed_loop: bool,
    memory: dict[str, np.ndarray],
    truth: Callable[[], TrueState] | None,
) -> Episode:
    """Execute step by step, re-observing after each; replan when the plan ends early (it was
    made before some object could be seen) or, in closed loop, when an observed cloud ends
    farther than REPLAN_DISTANCE from its prediction."""
    replans: list[PlanResult] = []
    current, index = first, 0
    origin = robot.positions()
    outcomes: list[StepOutcome] = []
    known = problem.static_facts()  # what no camera shows, as the executed steps left it
    looked = False
    while True:
        finished = index >= len(current.plan)
        if finished and current.complete:
            break
        if not finished:
            predicted = current.predicted[index] if index < len(current.predicted) else None
            outcomes.append(run_step(robot, current.plan[index], predicted, origin))
            index += 1
            if len(current.tracked) >= index:
                known = frozenset(current.tracked[index - 1])
            expected = predicted_clouds(current, index)
            seed = planner.config.seed + len(outcomes)
            observed = planner.detect(problem, robot.observe(), seed)
            shown = observed.scene.mask[0].tolist()
            hidden = [n for n, ok in zip(observed.names, shown, strict=True) if not ok]
            memory.update({n: expected[n] for n in hidden if n in expected})
            points = observed.scene.points[0].numpy()
            drift = _divergence(observed.names, points, hidden, expected)
            if index < len(current.plan) and (not closed_loop or drift <= REPLAN_DISTANCE):
                continue
            if index == len(current.plan) and current.complete:
                continue
            if index == len(current.plan) and _revealed_nothing(current, observed.names, shown):
                # A replan would make the same partial plan again, unless a look from above
                # the drawer shows what its walls hide from the scene's camera.
                seen = {} if looked else look_into(planner, problem, robot, seed, observed)
                looked = True
                if not seen:
                    break
                memory.update(seen)
        if len(replans) >= MAX_REPLANS:
            break
        replanned = plan_now(planner, problem, robot, memory, truth, known)
        replans.append(replanned)
        if replanned.status is not PlanStatus.SOLVED or not replanned.plan:
            break
        current, index, origin = replanned, 0, robot.positions()
    execution = check(robot, problem, tuple(outcomes), len(replans), known)
    return Episode(first, tuple(replans), execution)


def look_into(
    planner: Planner, problem: PlanningProblem, robot: Robot, seed: int, observed: Detection
) -> dict[str, np.ndarray]:
    """Clouds (P, 3) of the objects `observed` does not show that a second view, from above
    each drawer it shows, does: what the walls of an open drawer hide from the scene's camera.
    The view is aimed at the drawer's observed cloud (its centre, at its top)."""
    _, drawers = problem.types_of(observed.names)
    present = observed.scene.mask[0].numpy()
    points = observed.scene.points[0].numpy()
    hidden = [n for n, ok in zip(observed.names, present, strict=True) if not ok]
    seen: dict[str, np.ndarray] = {}
    for i in np.flatnonzero(drawers & present):
        centre = (points[i].max(0) + points[i].min(0)) / 2
        target = (float(centre[0]), float(centre[1]), float(points[i, :, 2].max()))
        view = robot.observe(LookAt(target, LOOK_DISTANCE, 0.0, LOOK_ELEVATION))
        clouds = planner.clouds(problem, view, seed)
        for name in hidden:
            if name not in seen and clouds.valid[clouds.names.index(name)]:
                seen[name] = clouds.cloud(name)
    return seen


def _revealed_nothing(plan: PlanResult, names: tuple[str, ...], shown: list[bool]) -> bool:
    """Whether the observation after a partial plan (one that stopped before an object no
    cloud showed) shows no object that the plan's own observation did not (e.g. a target
    hidden by the walls of a drawer that is already open all the way)."""
    before = {n for n, ok in zip(plan.names, plan.present, strict=True) if ok}
    return not plan.complete and {n for n, ok in zip(names, shown, strict=True) if ok} <= before


def _divergence(
    names: tuple[str, ...], points: np.ndarray, hidden: list[str], expected: dict[str, np.ndarray]
) -> float:
    """Largest distance (m, xy) by which an observed cloud's box leaves its predicted cloud's
    box, over the objects seen now (the observed box spans its points' 5th to 95th percentiles,
    so a few stray points do not count). One-sided, since a partly hidden object's cloud is a
    part of what was predicted: an object placed behind another shows less of itself, which
    moves its box centre by centimetres though it stands where it should."""
    worst = 0.0
    for i, name in enumerate(names):
        if name in hidden or name not in expected:
            continue
        low, high = np.quantile(points[i][:, :2], (0.05, 0.95), axis=0)
        box = expected[name][:, :2]
        out = np.maximum(box.min(0) - low, high - box.max(0))
        worst = max(worst, float(out.max()))
    return worst
