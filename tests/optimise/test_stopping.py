"""`evaluate(..., elites=E)` stops candidates that can no longer become elites: on a real
four-step packing problem (packing-4-0, the shipped delta model, uniform random candidates)
it rolls fewer candidates to the end, and the CEM's E best and their values are the same."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from p2p_tamp.data.problems import load_problem_scene
from p2p_tamp.optimise.cem import ranking
from p2p_tamp.optimise.evaluate import CONSTRAINTS, evaluate
from p2p_tamp.optimise.problem import OptimisationProblem
from p2p_tamp.planner.plan import Planner, PlannerConfig
from p2p_tamp.planner.problem import load_planning_problem
from p2p_tamp.sim.robot import SimRobot
from p2p_tamp.symbolic.planning import solve
from p2p_tamp.vocabulary import MAX_PARAMETERS
from tests.conftest import PROBLEMS

PACKING_4 = PROBLEMS / "test" / "packing" / "packing-4-0.pddl"
ELITES = 16


@pytest.fixture(scope="module")
def packing() -> tuple[Planner, OptimisationProblem, torch.Tensor]:
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    planner = Planner(PlannerConfig(), PROBLEMS.parent / "learned_models")
    problem = load_planning_problem(PACKING_4)
    with SimRobot(load_problem_scene(PACKING_4)) as robot:
        observation = robot.observe()
    detection = planner.detect(problem, observation, seed=0)
    skeleton = solve(problem.task, "pyperplan").skeleton
    assert skeleton is not None
    steps = problem.bindings.to_primitives(skeleton)
    goal = sorted(problem.task.goal().facts)
    opt = planner.optimisation_problem(problem, detection, observation.scene_map, steps, goal)
    rng = np.random.default_rng(0)
    params = np.zeros((256, opt.horizon, MAX_PARAMETERS), np.float32)
    for t, step in enumerate(opt.steps):
        params[:, t] = rng.uniform(step.low, step.high, size=(256, MAX_PARAMETERS))
        params[:, t, step.dims :] = 0.0
    yield planner, opt, torch.as_tensor(params)
    torch.set_num_threads(threads)


@pytest.mark.sim
@pytest.mark.parametrize("strategy", ["hybrid", "latent"])
def test_stopped_candidates_change_no_elite(
    packing: tuple[Planner, OptimisationProblem, torch.Tensor], strategy: str
) -> None:
    planner, problem, params = packing
    model = planner.checkpoint.model
    full = evaluate(model, strategy, problem, params)
    cut = evaluate(model, strategy, problem, params, ELITES)
    assert not full.stopped.any()
    assert cut.stopped.sum() >= 16, "uniform candidates on packing-4: many fail early"
    key_full, key_cut = ranking(full), ranking(cut)
    top_full = torch.argsort(key_full, descending=True)[:ELITES]
    top_cut = torch.argsort(key_cut, descending=True)[:ELITES]
    assert top_full.tolist() == top_cut.tolist()
    assert torch.allclose(key_full[top_full], key_cut[top_cut], atol=1e-5)
    assert not cut.stopped[top_cut].any()
    # what was rolled out is the same; a stopped candidate keeps its first violation
    kept = ~cut.stopped
    assert torch.allclose(full.score[kept], cut.score[kept], atol=1e-5)
    assert torch.all(cut.score[cut.stopped] == 0)
    for name in CONSTRAINTS:
        assert torch.equal(full.violations[name][kept], cut.violations[name][kept])
    first = lambda e: torch.stack(list(e.violations.values())).any(0).float().argmax(-1)  # noqa: E731
    assert torch.equal(first(full)[cut.stopped], first(cut)[cut.stopped])
