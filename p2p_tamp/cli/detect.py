"""`p2p detect`: the facts the model reads from a problem's point clouds, against its :init."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from p2p_tamp.cli.common import EXIT_OK, emit
from p2p_tamp.planner.methods import method_names
from p2p_tamp.shipped import MODELS

if TYPE_CHECKING:
    from p2p_tamp.planner.plan import Planner


def add(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    de = sub.add_parser("detect")
    de.add_argument(
        "problem", nargs="+", help="problem .pddl files (scene beside each), or catalogue folders"
    )
    de.add_argument("--domain", help="domain .pddl (default: domains/<name>.pddl found upwards)")
    de.add_argument(
        "--model-dir",
        default=str(MODELS),
        help="folder of the checkpoints (default: the shipped ones)",
    )
    de.add_argument("--method", choices=method_names(), default="points2plans")
    de.add_argument("--seed", type=int, default=0, help="farthest-point-sampling seed")
    de.add_argument("--json", action="store_true", help="one JSON object on stdout")
    de.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from p2p_tamp.planner.plan import Planner, PlannerConfig

    planner = Planner(PlannerConfig(method=args.method), args.model_dir)
    paths = [Path(p) for p in args.problem]
    if len(paths) == 1 and paths[0].suffix == ".pddl":
        return _one(args, planner, paths[0])
    return _many(args, planner, paths)


def _many(args: argparse.Namespace, planner: Planner, paths: list[Path]) -> int:
    """Precision and recall of detection per family over many problems (folders searched)."""
    import sys

    from p2p_tamp.evaluation.detection import detection_report

    problems = sorted(
        q
        for p in paths
        for q in (p.rglob("*.pddl") if p.is_dir() else [p])
        if not q.name.endswith(".detected.pddl")
    )
    if not problems:
        raise ValueError(f"no .pddl problems in {', '.join(map(str, paths))}")
    report = detection_report(planner, problems, None if args.json else sys.stderr)
    lines = [
        f"{'family':16} {'problems':>8} {'facts':>6} {'precision':>9} {'recall':>7}"
        f" {'+map: precision':>16} {'recall':>7}"
    ]
    for family, row in sorted(report.items(), key=lambda kv: (kv[0] == "all", kv[0])):
        lines.append(
            f"{family:16} {row['problems']:8d} {row['true_facts']:6d} "
            f"{row['precision']:9.3f} {row['recall']:7.3f}"
            f" {row['precision_with_map']:16.3f} {row['recall_with_map']:7.3f}"
        )
    emit(
        args,
        {"status": "ok", "model": planner.method.checkpoint, "families": report},
        "\n".join(lines),
    )
    return EXIT_OK


def _one(args: argparse.Namespace, planner: Planner, path: Path) -> int:
    from p2p_tamp.data.problems import load_problem_scene
    from p2p_tamp.detect import compare_facts
    from p2p_tamp.planner.problem import load_planning_problem
    from p2p_tamp.sim.robot import SimRobot

    problem = load_planning_problem(path, args.domain)
    with SimRobot(load_problem_scene(path)) as robot:
        observation = robot.observe()
    detection = planner.detect(problem, observation, args.seed)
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
