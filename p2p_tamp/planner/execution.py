"""Execution of a plan in simulation, primitive by primitive, and the success check.

Success: every goal fact holds in the true final state (`World.pddl_facts`), no primitive
interpenetrated beyond the simulator's tolerance, and nothing fell off its support. Each step
reports the manipulated object's predicted displacement against the executed one, both measured
from where the objects were when the plan was made.
"""

from __future__ import annotations

import numpy as np

from p2p_tamp.optimise.cem import PredictedStep
from p2p_tamp.planner.problem import PlanningProblem
from p2p_tamp.planner.records import ExecutionResult, PlanResult, PlanStep, StepOutcome
from p2p_tamp.sim.environment import DRAWER
from p2p_tamp.sim.execution import PENETRATION_TOLERANCE
from p2p_tamp.sim.world import World


def positions(world: World) -> dict[str, np.ndarray]:
    """Movable objects' positions (m, world frame) in the true state, and the drawer's offset
    from its closed pose (it slides along −y as it opens)."""
    out = {o.name: np.asarray(o.position, np.float64) for o in world.scene.objects}
    if world.has_part(DRAWER):
        out[DRAWER] = np.array([0.0, -world.drawer_opening, 0.0])
    return out


def run_step(
    world: World, step: PlanStep, predicted: PredictedStep | None, origin: dict[str, np.ndarray]
) -> StepOutcome:
    """Execute one primitive; displacements are measured from `origin` (positions at planning)."""
    target = step.target if step.target is not None else step.object
    done = world.apply(step.primitive, step.object, target, step.params)
    actual = positions(world)[step.object] - origin[step.object]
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
    world: World, problem: PlanningProblem, steps: tuple[StepOutcome, ...], replans: int = 0
) -> ExecutionResult:
    """The success check on the true state of `world` after `steps`."""
    failures = []
    for t, outcome in enumerate(steps):
        if outcome.penetration > PENETRATION_TOLERANCE:
            failures.append(f"step {t + 1} interpenetrated by {100 * outcome.penetration:.1f} cm")
        # An object that tipped over is a failure unless a later step picks it up and places it.
        later = {s.object for s in steps[t + 1 :]}
        fallen = [name for name in outcome.fell if name not in later]
        if fallen:
            failures.append(f"step {t + 1}: {', '.join(fallen)} fell")
    final = tuple(sorted(set(world.pddl_facts()) | problem.static_facts()))
    missing = tuple(sorted(problem.task.goal().facts - set(final)))
    if missing:
        failures.insert(0, "goal not met: " + ", ".join(map(str, missing)))
    reason = "; ".join(failures) or "goal met"
    return ExecutionResult(not failures, reason, steps, missing, final, replans)


def execute(world: World, problem: PlanningProblem, result: PlanResult) -> ExecutionResult:
    """Run `result.plan` open loop in `world` (which it changes) and check the goal."""
    origin = positions(world)
    steps = tuple(
        run_step(world, step, result.predicted[t] if t < len(result.predicted) else None, origin)
        for t, step in enumerate(result.plan)
    )
    return check(world, problem, steps)
