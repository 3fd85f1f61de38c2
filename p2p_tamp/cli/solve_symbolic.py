"""`p2p solve-symbolic`."""

from __future__ import annotations

import argparse

from p2p_tamp.cli.common import EXIT_BAD_INPUT, EXIT_NO_PLAN, EXIT_OK, emit, positive
from p2p_tamp.symbolic.planning import PLANNERS


def add(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    solve = sub.add_parser("solve-symbolic")
    solve.add_argument("domain")
    solve.add_argument("problem")
    solve.add_argument("--planner", choices=PLANNERS, default="fast-downward")
    solve.add_argument("--timeout", type=positive, default=60.0, help="seconds (default 60)")
    solve.add_argument("--json", action="store_true", help="one JSON object on stdout")
    solve.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from p2p_tamp.symbolic.pddl import load_task
    from p2p_tamp.symbolic.planning import solve
    from p2p_tamp.symbolic.records import PlanStatus

    task = load_task(args.domain, args.problem)
    result = solve(task, args.planner, args.timeout)
    plan = [str(a) for a in result.skeleton.actions] if result.skeleton else None
    payload = {
        "status": result.status.value,
        "planner": result.planner,
        "problem": task.name,
        "plan": plan,
        "valid": result.valid,
        "seconds": round(result.seconds, 4),
        "message": result.message,
    }
    human = [f"{task.name}: {result.status.value} by {result.planner} in {result.seconds:.2f} s"]
    if plan is not None:
        human += [f"  {i + 1:2d}. {a}" for i, a in enumerate(plan)]
        human.append(f"validation: {'valid' if result.valid else 'INVALID ' + result.message}")
    elif result.message:
        human.append(f"  {result.message}")
    emit(args, payload, "\n".join(human))
    if result.status == PlanStatus.SOLVED:
        return EXIT_OK if result.valid else EXIT_NO_PLAN
    return EXIT_BAD_INPUT if result.status == PlanStatus.ERROR else EXIT_NO_PLAN
