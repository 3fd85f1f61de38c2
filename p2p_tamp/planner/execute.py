"""Execution of a plan in simulation, primitive by primitive, and the success check.

Success: every goal fact holds in the true final state (`World.pddl_facts`), no primitive
interpenetrated beyond the simulator's tolerance, and nothing fell off its support. Each step
reports the manipulated object's predicted displacement against the executed one.
"""

from __future__ import annotations

import numpy as np

from p2p_tamp.planner.problem import PlanningProblem
from p2p_tamp.planner.records import ExecutionResult, PlanResult, StepOutcome
from p2p_tamp.sim.execution import PENETRATION_TOLERANCE
from p2p_tamp.sim.world import World
from p2p_tamp.symbolic.records import Fact


def _position(world: World, name: str) -> np.ndarray:
    scene = world.scene
    for obj in scene.objects:
        if obj.name == name:
            return np.asarray(obj.position, np.float64)
    return np.zeros(3)  # a drawer: its displacement is not tracked here


def execute(world: World, problem: PlanningProblem, result: PlanResult) -> ExecutionResult:
    """Run `result.plan` in `world` (which it changes) and check the goal on the true state."""
    start = {o.name: np.asarray(o.position, np.float64) for o in world.scene.objects}
    outcomes = []
    failures = []
    for t, step in enumerate(result.plan):
        target = step.target if step.target is not None else step.object
        done = world.apply(step.primitive, step.object, target, step.params)
        actual = _position(world, step.object) - start.get(step.object, np.zeros(3))
        predicted = None
        error = None
        if t < len(result.predicted):
            moved = result.predicted[t].displacements.get(step.object)
            if moved is not None:
                predicted = moved
                error = float(np.linalg.norm(np.subtract(moved[:2], actual[:2])))
        outcomes.append(
            StepOutcome(
                str(step),
                predicted,
                (float(actual[0]), float(actual[1]), float(actual[2])),
                error,
                done.penetration,
                done.fell,
                done.stable,
            )
        )
        if done.penetration > PENETRATION_TOLERANCE:
            failures.append(f"step {t + 1} interpenetrated by {100 * done.penetration:.1f} cm")
        if done.fell:
            failures.append(f"step {t + 1}: {', '.join(done.fell)} fell")
    final = tuple(sorted(set(world.pddl_facts()) | problem.static_facts()))
    missing = tuple(sorted(problem.task.goal().facts - set(final)))
    if missing:
        failures.insert(0, "goal not met: " + ", ".join(map(str, missing)))
    return ExecutionResult(
        not failures, "; ".join(failures) or "goal met", tuple(outcomes), missing, final
    )


def goal_holds(facts: set[Fact], goal: frozenset[Fact]) -> bool:
    return goal <= facts
