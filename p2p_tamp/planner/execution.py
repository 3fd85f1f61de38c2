"""Execution of a plan on a robot, primitive by primitive, and the success check.

Success: every goal fact holds in the final state as the robot judges it (the simulator: the
true state), no primitive interpenetrated beyond the robot's tolerance, and nothing fell off its
support. Each step reports the manipulated object's predicted displacement against the executed
one, both measured from where the objects were when the plan was made.
"""

from __future__ import annotations

import numpy as np

from p2p_tamp.optimise.cem import PredictedStep
from p2p_tamp.planner.problem import PlanningProblem
from p2p_tamp.planner.records import ExecutionResult, PlanResult, PlanStep, StepOutcome
from p2p_tamp.planner.robot import Robot
from p2p_tamp.symbolic.records import Fact


def run_step(
    robot: Robot, step: PlanStep, predicted: PredictedStep | None, origin: dict[str, np.ndarray]
) -> StepOutcome:
    """Execute one primitive; displacements are measured from `origin` (positions at planning)."""
    done = robot.execute(step)
    actual = robot.positions()[step.object] - origin[step.object]
    moved = None if predicted is None else predicted.displacements.get(step.object)
    error = None if moved is None else float(np.linalg.norm(np.subtract(moved[:2], actual[:2])))
    return StepOutcome(
        str(step),
        step.object,
        moved,
        (float(actual[0]), float(actual[1]), float(actual[2])),
        error,
        done.penetration,
        done.fell,
        done.stable,
    )


def check(
    robot: Robot,
    problem: PlanningProblem,
    steps: tuple[StepOutcome, ...],
    replans: int = 0,
    known: frozenset[Fact] | None = None,
) -> ExecutionResult:
    """The success check on the state of `robot` after `steps`: its perceived facts, and the
    facts no camera shows as the executed steps' symbolic effects left them (`known`; default:
    the problem's :init's)."""
    failures = []
    for t, outcome in enumerate(steps):
        if outcome.penetration > robot.penetration_tolerance:
            failures.append(f"step {t + 1} interpenetrated by {100 * outcome.penetration:.1f} cm")
        # An object that tipped over is a failure unless a later step picks it up and places it.
        later = {s.object for s in steps[t + 1 :]}
        fallen = [name for name in outcome.fell if name not in later]
        if fallen:
            failures.append(f"step {t + 1}: {', '.join(fallen)} fell")
    tracked = problem.static_facts() if known is None else known
    final = tuple(sorted(robot.facts() | tracked))
    missing = tuple(sorted(problem.task.goal().facts - set(final)))
    if missing:
        failures.insert(0, "goal not met: " + ", ".join(map(str, missing)))
    reason = "; ".join(failures) or "goal met"
    return ExecutionResult(not failures, reason, steps, missing, final, replans)


def execute(robot: Robot, problem: PlanningProblem, result: PlanResult) -> ExecutionResult:
    """Run `result.plan` open loop on `robot` (which it changes) and check the goal."""
    origin = robot.positions()
    steps = tuple(
        run_step(robot, step, result.predicted[t] if t < len(result.predicted) else None, origin)
        for t, step in enumerate(result.plan)
    )
    return check(robot, problem, steps, known=known_after(problem, result, len(steps)))


def known_after(problem: PlanningProblem, result: PlanResult, done: int) -> frozenset[Fact]:
    """The facts no camera shows after `done` steps of `result` (the problem's :init's before
    any, or for a plan that does not say)."""
    if done and len(result.tracked) >= done:
        return frozenset(result.tracked[done - 1])
    return problem.static_facts()
