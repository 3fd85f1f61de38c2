"""`p2p detect`: the facts the model reads from a problem's point clouds, against its :init."""

from __future__ import annotations

import argparse

from p2p_tamp.cli.common import EXIT_OK, emit
from p2p_tamp.planner.methods import method_names


def add(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    de = sub.add_parser("detect", help="detected facts with probabilities, against the :init")
    de.add_argument("problem", help="a problem .pddl with its .scene.json beside it")
    de.add_argument("--domain", help="domain .pddl (default: domains/<name>.pddl found upwards)")
    de.add_argument("--model-dir", default="learned_models", help="where the checkpoints are")
    de.add_argument("--method", choices=method_names(), default="points2plans")
    de.add_argument("--seed", type=int, default=0, help="farthest-point-sampling seed")
    de.add_argument("--json", action="store_true", help="one JSON object on stdout")
    de.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from p2p_tamp.detect import compare_facts
    from p2p_tamp.planner.plan import Planner, PlannerConfig
    from p2p_tamp.planner.problem import load_planning_problem
    from p2p_tamp.sim.world import World

    problem = load_planning_problem(args.problem, args.domain)
    planner = Planner(PlannerConfig(method=args.method), args.model_dir)
    with World(problem.scene) as world:
        detection = planner.observe(problem, world, args.seed)
    diff = compare_facts((f.fact for f in detection.facts), problem.true_geometric_facts())
    hidden = [n for n, ok in zip(detection.names, detection.scene.mask[0], strict=True) if not ok]
    payload = {
        "status": "ok",
        "problem": problem.name,
        "model": planner.method.checkpoint,
        "facts": [
            {"fact": str(f.fact), "probability": round(f.probability, 4)} for f in detection.facts
        ],
        "missing": [str(f) for f in diff.missing],
        "spurious": [str(f) for f in diff.spurious],
        "hidden": hidden,
        "precision": diff.precision,
        "recall": diff.recall,
    }
    lines = [
        f"{problem.name}: {len(detection.facts)} facts detected from {len(detection.names)} clouds"
    ]
    lines += [f"  {f.fact}  p={f.probability:.3f}" for f in detection.facts]
    lines.append(
        "against :init: "
        + (
            "all match"
            if not (diff.missing or diff.spurious)
            else f"missing {', '.join(map(str, diff.missing)) or 'none'}; "
            f"spurious {', '.join(map(str, diff.spurious)) or 'none'}"
        )
    )
    if hidden:
        lines.append("not visible: " + ", ".join(hidden))
    emit(args, payload, "\n".join(lines))
    return EXIT_OK
