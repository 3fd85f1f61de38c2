"""`p2p goal`: a goal in plain words, read without an LLM, as the PDDL goal over a problem's
objects; or, with --heldout, how many phrasings of a fixed held-out set read right."""

from __future__ import annotations

import argparse

from p2p_tamp.cli.common import EXIT_NO_PLAN, EXIT_OK, emit


def add(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    go = sub.add_parser("goal")
    go.add_argument("problem", nargs="?", help="a problem .pddl with its .scene.json beside it")
    go.add_argument("text", nargs="?", help='e.g. "put all the cups on the low shelf"')
    go.add_argument("--domain", help="domain .pddl (default: domains/<name>.pddl found upwards)")
    go.add_argument(
        "--heldout",
        metavar="FILE",
        help="instead: score a held-out set (problems/goal_phrasings.json) and list the misses",
    )
    go.add_argument("--json", action="store_true", help="one JSON object on stdout")
    go.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from p2p_tamp.data.problems import load_problem_scene
    from p2p_tamp.language.goals import SceneVocabulary, heldout_accuracy, parse_goal
    from p2p_tamp.planner.problem import load_planning_problem

    if args.heldout:
        report = heldout_accuracy(args.heldout)
        misses = [
            {
                "text": f.text,
                "problem": f.problem,
                "expected": str(f.expected),
                "got": str(f.got) if f.got is not None else None,
                "error": f.error,
            }
            for f in report.failures
        ]
        payload = {"status": "ok", "total": report.total, "correct": report.correct}
        payload["misses"] = misses
        lines = [f"{report.correct}/{report.total} phrasings read as the expected goal"]
        lines += [
            f"  {m['problem']}: {m['text']!r}: expected {m['expected']}, got "
            + str(m["got"] or m["error"])
            for m in misses
        ]
        emit(args, payload, "\n".join(lines))
        return EXIT_OK if not misses else EXIT_NO_PLAN
    if args.problem is None or args.text is None:
        raise ValueError("p2p goal needs PROBLEM and TEXT (or --heldout FILE)")
    problem = load_planning_problem(args.problem, args.domain)
    scene = load_problem_scene(args.problem)
    goal = parse_goal(args.text, SceneVocabulary.from_problem(problem, scene))
    facts = [f.pddl() for f in sorted(goal.facts)]
    emit(
        args,
        {"status": "ok", "problem": problem.name, "goal": facts},
        "(:goal (and " + " ".join(facts) + "))",
    )
    return EXIT_OK
