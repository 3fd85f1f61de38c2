"""`p2p propose`: the skeletons a proposer offers for a problem, from the facts detected in its
point clouds (or, with --true-init, from its :init), and what enumeration's pruning saves."""

from __future__ import annotations

import argparse
import itertools
import time
from typing import TYPE_CHECKING

from p2p_tamp.cli.common import EXIT_NO_PLAN, EXIT_OK, emit, positive, positive_int
from p2p_tamp.proposers import proposer_names
from p2p_tamp.shipped import MODELS
from p2p_tamp.symbolic.planning import PLANNERS

if TYPE_CHECKING:
    pass


def add(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    pr = sub.add_parser("propose")
    pr.add_argument("problem", help="a problem .pddl with its .scene.json beside it")
    pr.add_argument("--domain", help="domain .pddl (default: domains/<name>.pddl found upwards)")
    pr.add_argument("--proposer", choices=proposer_names(), default="pddl")
    pr.add_argument("--planner", choices=PLANNERS, default="fast-downward", help="for pddl")
    pr.add_argument("--count", type=positive_int, default=5, help="skeletons to list")
    pr.add_argument("--depth", type=positive_int, default=12, help="most PDDL actions")
    pr.add_argument("--timeout", type=positive, default=60.0, help="seconds per planner call")
    pr.add_argument(
        "--model-dir",
        default=str(MODELS),
        help="folder of the checkpoints (default: the shipped ones)",
    )
    pr.add_argument("--true-init", action="store_true", help="the :init, not detected facts")
    pr.add_argument(
        "--pruning",
        type=positive_int,
        metavar="DEPTH",
        help="also count enumerated sequences up to DEPTH with and without pruning",
    )
    pr.add_argument("--json", action="store_true", help="one JSON object on stdout")
    pr.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from p2p_tamp.data.problems import load_problem_scene
    from p2p_tamp.planner.plan import Planner, PlannerConfig
    from p2p_tamp.planner.problem import load_planning_problem
    from p2p_tamp.proposers import ProposerConfig, build_proposer
    from p2p_tamp.proposers.enumerate import count_sequences
    from p2p_tamp.sim.robot import SimRobot
    from p2p_tamp.symbolic.successors import TransitionModel

    problem = load_planning_problem(args.problem, args.domain)
    task = problem.task
    if not args.true_init:
        planner = Planner(PlannerConfig(), args.model_dir)
        with SimRobot(load_problem_scene(args.problem)) as robot:
            observation = robot.observe()
        _, state = planner.estimate(problem, observation)
        task = task.with_initial_state(state)
    config = ProposerConfig(depth=args.depth, timeout=args.timeout, planner=args.planner)
    proposer = build_proposer(args.proposer, config)
    rows = []
    with TransitionModel(task) as transitions:
        start = time.perf_counter()
        for proposal in itertools.islice(
            proposer.propose(task, problem.bindings, transitions), args.count
        ):
            rows.append(
                {
                    "skeleton": str(proposal.skeleton),
                    "note": proposal.note,
                    "reaches_goal": proposal.reaches_goal,
                    "seconds": round(time.perf_counter() - start, 3),
                }
            )
        counts = count_sequences(task, transitions, args.pruning) if args.pruning else []
    payload = {
        "status": "ok" if rows else "no-skeleton",
        "problem": problem.name,
        "proposer": args.proposer,
        "skeletons": rows,
        "pruning": [c.__dict__ for c in counts],
    }
    lines = [f"{problem.name}: {len(rows)} skeletons from {args.proposer}"]
    for i, row in enumerate(rows, 1):
        goal = "reaches the goal" if row["reaches_goal"] else "does not reach the goal"
        lines.append(f"  {i}. {row['skeleton']}  [{row['note']}; {goal}; {row['seconds']} s]")
    for c in counts:
        if c.unpruned:
            lines.append(
                f"  depth {c.depth}: {c.unpruned} sequences, {c.pruned} after pruning "
                f"({c.unpruned - c.pruned} removed), {c.reaching_goal} reach the goal"
            )
    emit(args, payload, "\n".join(lines))
    return EXIT_OK if rows else EXIT_NO_PLAN
