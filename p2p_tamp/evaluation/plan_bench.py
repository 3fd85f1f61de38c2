"""`p2p bench plan`: planning speed on 4-object constrained packing.

* plan: wall time from the camera to a plan (the simulator's render, then `Planner.plan`:
  segment, encode, detect, propose, optimise) on shipped test problems, median over problems;
* rollout: the batched hybrid rollout of one CEM population (first observation encoded once and
  broadcast, only moved clouds re-encoded) against Algorithm 1 as written (a loop over the K
  candidates that encodes o_1 and re-encodes every object after every step), same model, same K;
* stopping: `Planner.plan` with the CEM stopping candidates that can no longer become elites
  against rolling every candidate to the end, problem by problem in turn.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from p2p_tamp.data.problems import load_problem_scene
from p2p_tamp.model.rd_model import RDModel, action_input
from p2p_tamp.optimise.evaluate import evaluate
from p2p_tamp.optimise.problem import OptimisationProblem
from p2p_tamp.planner.plan import Planner, PlannerConfig
from p2p_tamp.planner.problem import load_planning_problem
from p2p_tamp.rollout.strategies import MOVE_THRESHOLD
from p2p_tamp.shipped import MODELS
from p2p_tamp.sim.robot import SimRobot
from p2p_tamp.symbolic.planning import solve
from p2p_tamp.translate import action_rows
from p2p_tamp.vocabulary import MAX_PARAMETERS, PRIMITIVES


def bench_plan(
    problems: list[Path], config: PlannerConfig, model_dir: str = str(MODELS)
) -> dict[str, object]:
    """Median seconds of `Planner.plan` over `problems` (each planned once, after a warm-up)."""
    planner = Planner(config, model_dir)
    seconds, statuses = [], []
    warm = load_planning_problem(problems[0])
    with SimRobot(load_problem_scene(problems[0])) as robot:
        planner.plan(warm, robot.observe())  # first call: lazy imports, allocator warm-up
    for path in problems:
        problem = load_planning_problem(path)
        with SimRobot(load_problem_scene(path)) as robot:
            start = time.perf_counter()
            result = planner.plan(problem, robot.observe())
            seconds.append(time.perf_counter() - start)
            statuses.append(result.status.value)
    return {
        "median_seconds": statistics.median(seconds),
        "seconds": [round(s, 3) for s in seconds],
        "statuses": statuses,
    }


def bench_stopping(
    problems: list[Path], config: PlannerConfig, model_dir: str = str(MODELS)
) -> dict[str, object]:
    """Seconds of `Planner.plan` on each of `problems` with `config.cem.stop_candidates` off and
    on, one after the other (after a warm-up), and whether the two plans are the same."""
    planner = Planner(config, model_dir)
    modes = {
        "all_rolled": replace(config, cem=replace(config.cem, stop_candidates=False)),
        "stopped": replace(config, cem=replace(config.cem, stop_candidates=True)),
    }
    seconds: dict[str, list[float]] = {name: [] for name in modes}
    same: list[bool] = []
    for index, path in enumerate(problems):
        problem = load_planning_problem(path)
        plans = []
        with SimRobot(load_problem_scene(path)) as robot:
            observation = robot.observe()
            if index == 0:
                planner.plan(problem, observation)  # first call: lazy imports, allocator warm-up
            for name, mode in modes.items():
                planner.config = mode
                start = time.perf_counter()
                result = planner.plan(problem, observation)
                seconds[name].append(time.perf_counter() - start)
                plans.append(
                    (result.status, [(s.primitive, s.object, s.params) for s in result.plan])
                )
        (status_a, steps_a), (status_b, steps_b) = plans
        same.append(
            status_a == status_b
            and len(steps_a) == len(steps_b)
            and all(
                a[:2] == b[:2] and np.allclose(a[2], b[2], atol=1e-5)
                for a, b in zip(steps_a, steps_b, strict=True)
            )
        )
    ratios = [a / b for a, b in zip(seconds["all_rolled"], seconds["stopped"], strict=True)]
    return {
        "median_speedup": statistics.median(ratios),
        "seconds": {name: [round(v, 2) for v in values] for name, values in seconds.items()},
        "same_plans": sum(same),
        "problems": [p.stem for p in problems],
    }


def loop_rollout(model: RDModel, problem: OptimisationProblem, params: torch.Tensor) -> float:
    """Algorithm 1 as written, per candidate: encode o_1, then after each step move the points
    and re-encode every object. Returns the seconds it took (constraints not included)."""
    detection = problem.detection
    names = detection.names
    steps = [(s.primitive, s.obj, s.target) for s in problem.steps]
    points0, mask, slots = detection.scene.points, detection.scene.mask, detection.scene.slots
    place = PRIMITIVES.index("pick_and_place")
    start = time.perf_counter()
    with torch.no_grad():
        for j in range(params.shape[0]):
            actions = action_rows(names, steps, params[j : j + 1])
            points = points0.clone()
            z = model.encode(points, mask, slots)
            for t in range(len(steps)):
                primitive, moved = actions.primitive[:, t], actions.moved[:, t]
                surface = actions.surface[:, t]
                a = action_input(model, points, primitive, moved, actions.params[:, t])
                dp = model.step(z, mask, primitive, moved, surface, a, slots).dp
                shift = torch.zeros_like(points[..., 0, :])
                shift[..., :2] = dp * (dp.norm(dim=-1, keepdim=True) > MOVE_THRESHOLD)
                if int(primitive[0]) == place and int(surface[0]) >= 0:
                    m, s = int(moved[0]), int(surface[0])
                    shift[0, m, 2] = points[0, s, :, 2].amax() - points[0, m, :, 2].amin()
                points = points + shift.unsqueeze(-2)
                z = model.encode(points, mask, slots)
                model.decode(z)
    return time.perf_counter() - start


def bench_rollout(
    problem_path: Path, samples: int = 256, model_dir: str = str(MODELS), seed: int = 0
) -> dict[str, object]:
    """Seconds of one batched population rollout + constraint check against the per-candidate
    loop, on the first pyperplan skeleton of `problem_path`."""
    planner = Planner(PlannerConfig(), model_dir)
    problem = load_planning_problem(problem_path)
    with SimRobot(load_problem_scene(problem_path)) as robot:
        observation = robot.observe()
    detection = planner.detect(problem, observation, seed)
    skeleton = solve(problem.task, "pyperplan").skeleton
    assert skeleton is not None
    opt = planner.optimisation_problem(
        problem,
        detection,
        observation.scene_map,
        problem.bindings.to_primitives(skeleton),
        sorted(problem.task.goal().facts),
    )
    rng = np.random.default_rng(seed)
    params = np.zeros((samples, opt.horizon, MAX_PARAMETERS), np.float32)
    for t, step in enumerate(opt.steps):
        params[:, t] = rng.uniform(step.low, step.high, size=(samples, MAX_PARAMETERS))
        params[:, t, step.dims :] = 0.0
    tensor = torch.as_tensor(params)
    model = planner.checkpoint.model
    evaluate(model, "hybrid", opt, tensor[:8])  # warm-up
    start = time.perf_counter()
    evaluate(model, "hybrid", opt, tensor)
    batched = time.perf_counter() - start
    looped = loop_rollout(model, opt, tensor)
    return {
        "samples": samples,
        "horizon": opt.horizon,
        "objects": len(detection.names),
        "batched_seconds": batched,
        "loop_seconds": looped,
        "speedup": looped / batched,
    }
