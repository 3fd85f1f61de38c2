"""`p2p plan`: plan from a problem's point clouds, those of its simulator scene or an observation's
files (`--observation`); with --execute, run it in simulation."""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict
from pathlib import Path

from p2p_tamp.cli.common import (
    EXIT_NO_PLAN,
    EXIT_OK,
    add_judging_arguments,
    add_llm_arguments,
    emit,
    llm_settings,
    non_negative,
    non_negative_int,
    positive,
    positive_int,
)
from p2p_tamp.planner.methods import method_names
from p2p_tamp.proposers import fallback_chain, proposer_names
from p2p_tamp.shipped import MODELS
from p2p_tamp.symbolic.planning import PLANNERS


def add(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    pl = sub.add_parser("plan")
    pl.add_argument(
        "problem", help="a problem .pddl (with its .scene.json beside it, unless --observation)"
    )
    pl.add_argument(
        "--observation",
        metavar="DIR",
        help="plan from observation.npz and map.json in DIR (`p2p observe` writes them; "
        "README: the format), without the simulator",
    )
    pl.add_argument("--map", help="with --observation: the map file (default DIR/map.json)")
    pl.add_argument("--domain", help="domain .pddl (default: domains/<name>.pddl found upwards)")
    pl.add_argument(
        "--model-dir",
        default=str(MODELS),
        help="folder of the checkpoints (default: the shipped ones)",
    )
    pl.add_argument(
        "--proposer",
        choices=proposer_names(),
        default="pddl",
        help="first proposer; the ones after it in the fallback chain follow (default pddl)",
    )
    pl.add_argument("--planner", choices=PLANNERS, default="fast-downward", help="for pddl")
    pl.add_argument(
        "--goal",
        metavar="TEXT",
        help="the goal in plain words instead of the problem's (e.g. \"put all the cups on "
        'the low shelf"); the llm proposer also reads it as the instruction',
    )
    pl.add_argument(
        "--no-feasibility-facts",
        action="store_true",
        help="leave Blocking out of the state the proposers see (Points2Plans−Feasibility)",
    )
    pl.add_argument(
        "--mask-kernel",
        type=int,
        default=0,
        help="segmentation noise on every observation: erode or dilate each mask by a square "
        "kernel of this many pixels (the paper's appendix: 5 small, 10 large; default 0 none)",
    )
    pl.add_argument(
        "--clean-masks",
        action="store_true",
        help="clean every observation's masks with depth before making clouds: regrow eroded "
        "masks, cut dilated ones at depth jumps, drop the table rim around each base",
    )
    add_llm_arguments(pl)
    pl.add_argument("--method", choices=method_names(), default="points2plans")
    pl.add_argument("--samples", type=positive_int, default=256, help="CEM samples K")
    pl.add_argument("--iterations", type=positive_int, default=4, help="CEM iterations I")
    pl.add_argument("--elites", type=positive_int, default=16, help="CEM elites E")
    pl.add_argument("--success", type=float, default=0.9, help="ε_s on the goal score")
    pl.add_argument(
        "--clearance",
        type=non_negative,
        default=None,
        help="gap (m) the optimiser keeps between a placed object's predicted footprint and "
        "the others' (default: PlannerConfig's, 4 mm)",
    )
    add_judging_arguments(pl)
    pl.add_argument("--depth", type=positive_int, default=12, help="most PDDL actions per plan")
    pl.add_argument("--skeletons", type=positive_int, default=4, help="per proposer, at most")
    pl.add_argument("--seed", type=int, default=0)
    pl.add_argument("--timeout", type=positive, default=120.0, help="seconds for planning")
    pl.add_argument(
        "--threads", type=non_negative_int, default=0, help="torch CPU threads (0: default)"
    )
    pl.add_argument("--execute", action="store_true", help="run the plan in simulation")
    pl.add_argument(
        "--closed-loop",
        action="store_true",
        help="with --execute: re-observe after each primitive, replan when it diverges",
    )
    pl.add_argument(
        "--out",
        help="folder for plan.json, plan.html (the 3D view), plan.png and the detected problem",
    )
    pl.add_argument("--json", action="store_true", help="one JSON object on stdout")
    pl.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from p2p_tamp.optimise.cem import CemConfig
    from p2p_tamp.planner.episode import Episode, run_episode
    from p2p_tamp.planner.plan import Planner, PlannerConfig
    from p2p_tamp.planner.problem import load_planning_problem
    from p2p_tamp.planner.records import PlanStatus
    from p2p_tamp.proposers import ProposerConfig

    if args.closed_loop and not args.execute:
        raise ValueError("--closed-loop needs --execute")
    if args.map and not args.observation:
        raise ValueError("--map needs --observation")
    if args.observation and args.execute:
        raise ValueError(
            "--execute needs a simulator scene; --observation has nothing to execute on"
        )
    if args.observation and args.goal is not None:
        raise ValueError(
            "--goal reads object descriptions (colours, classes) from the simulator scene; "
            "with --observation, put the goal in the problem's PDDL"
        )
    if args.threads:
        import torch

        torch.set_num_threads(args.threads)
    problem = load_planning_problem(args.problem, args.domain)
    observation, scene = None, None
    if args.observation:
        from p2p_tamp.perception.observation import load_observation

        observation = load_observation(args.observation, args.map)
    else:
        from p2p_tamp.data.problems import load_problem_scene

        scene = load_problem_scene(args.problem)
    if args.goal is not None and scene is not None:
        from p2p_tamp.language.goals import SceneVocabulary, parse_goal

        vocabulary = SceneVocabulary.from_problem(problem, scene)
        problem = problem.with_goal(parse_goal(args.goal, vocabulary))
    config = PlannerConfig(
        method=args.method,
        proposers=fallback_chain(args.proposer),
        proposer=ProposerConfig(
            depth=args.depth,
            timeout=args.timeout,
            planner=args.planner,
            instruction=args.goal or "",
            llm=llm_settings(args) if args.proposer == "llm" else None,
        ),
        cem=CemConfig(
            samples=args.samples,
            iterations=args.iterations,
            elites=min(args.elites, args.samples),
            success=args.success,
        ),
        skeletons=args.skeletons,
        timeout=args.timeout,
        seed=args.seed,
        feasibility_facts=not args.no_feasibility_facts,
        mask_kernel=args.mask_kernel,
        clean_masks=args.clean_masks,
        **({} if args.clearance is None else {"clearance": args.clearance}),
        constraints=args.constraints,
        prefer=args.prefer,
        extents=args.extents,
    )
    planner = Planner(config, args.model_dir)
    initial = final = None
    if observation is not None:
        episode = Episode(planner.plan(problem, observation), (), None)
        scene_map = observation.scene_map
    else:
        from p2p_tamp.sim.robot import SimRobot

        assert scene is not None
        with SimRobot(scene) as robot:
            initial = robot.world.render().rgb if args.out else None
            scene_map = robot.scene_map()
            episode = run_episode(
                planner,
                problem,
                robot,
                execute_plan=args.execute,
                closed_loop=args.closed_loop,
                truth=robot.truth,
            )
            final = robot.world.render().rgb if args.out and args.execute else None
    result, execution = episode.plan, episode.execution
    payload = {
        "status": result.status.value,
        "plan": result.to_dict(),
        "fallbacks": [asdict(f) for f in result.proposer_log.fallbacks],
        "execution": execution.to_dict() if execution is not None else None,
        "replans": [r.to_dict() for r in episode.replans],
    }
    if args.out:
        from p2p_tamp.evaluation.plan_picture import plan_picture
        from p2p_tamp.evaluation.view import view_data, write_page

        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        view = view_data(result, execution, scene_map)
        written = {**payload, "view": view.to_dict()}  # what `p2p view` draws the page from
        (out / "plan.json").write_text(json.dumps(written, indent=1, sort_keys=True))
        write_page(view, out / "plan.html")
        (out / f"{result.problem}.detected.pddl").write_text(result.detected_problem)
        if result.proposer_log.transcript:
            messages = [asdict(m) for m in result.proposer_log.transcript]
            (out / "messages.json").write_text(json.dumps(messages, indent=1))
        plan_picture(result, initial, final, out / "plan.png")
        payload["out"] = str(out)
    emit(args, payload, _describe(result, execution, args.out))
    for fallback in result.proposer_log.fallbacks:  # never silent: the proposer asked for
        print(f"p2p plan: warning: {fallback}", file=sys.stderr)
    if result.status is not PlanStatus.SOLVED:
        if not args.json:
            print(f"p2p plan: {result.status.value}: {result.message}", file=sys.stderr)
        return EXIT_NO_PLAN
    if execution is not None and not execution.success:
        return EXIT_NO_PLAN
    return EXIT_OK


def _describe(result, execution, out) -> str:  # type: ignore[no-untyped-def]
    s = result.seconds
    lines = [
        f"{result.problem}: {result.status.value} with {result.method} "
        f"(proposer {result.proposer or '-'}) in {s.total:.1f} s "
        f"(perception {s.perception:.1f}, proposing {s.proposing:.1f}, "
        f"optimising {s.optimising:.1f})",
        "detected: " + ", ".join(str(f.fact) for f in result.detected),
    ]
    if result.plan:
        lines.append(f"plan (predicted goal score {result.score:.3f}):")
        lines += [f"  {i + 1}. {step}" for i, step in enumerate(result.plan)]
    if result.message:
        lines.append(result.message)
    if result.unscored:
        lines.append("not scored by the model: " + ", ".join(map(str, result.unscored)))
    if result.status.value != "solved" or not result.plan:
        lines.append("skeletons tried:")
        lines += [f"  {a.skeleton}\n    {a.why()}" for a in result.attempts] or ["  none"]
    if execution is not None:
        lines.append(
            f"execution: {'success' if execution.success else 'FAILED'}: {execution.reason}"
        )
        for step in execution.steps:
            error = "" if step.error is None else f", {100 * step.error:.1f} cm from predicted"
            lines.append(
                f"  {step.step}: moved ({step.actual[0]:+.3f}, {step.actual[1]:+.3f}) m{error}"
            )
        if execution.replans:
            lines.append(f"replanned {execution.replans} times")
    if out:
        lines.append(
            f"wrote plan.json, plan.html, plan.png and {result.problem}.detected.pddl in {out}"
        )
    return "\n".join(lines)
