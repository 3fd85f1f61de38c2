"""A sweep: plan and execute every shipped test problem of a family and size with one method and
proposer, in worker processes (one PyBullet client and one model each), and count outcomes.

Failure reasons are counted as the planner and execution report them: no skeleton, infeasible
(every candidate violated a constraint), timeout, below threshold (executed anyway), execution
failed (goal not met, fell, interpenetrated). `run_trial` is the one trial (plan, execute,
classify) that `p2p evaluate` (`evaluation/runner.py`) runs too.
"""

from __future__ import annotations

import multiprocessing
import statistics
import sys
from collections import Counter
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Final, TextIO

from p2p_tamp.planner.plan import PlannerConfig
from p2p_tamp.planner.records import PlanResult, PlanStatus
from p2p_tamp.processes import die_with_parent
from p2p_tamp.progress import ProgressBar
from p2p_tamp.shipped import MODELS
from p2p_tamp.symbolic.records import GroundAction, Skeleton

if TYPE_CHECKING:
    from p2p_tamp.perception.scene_map import SceneMap
    from p2p_tamp.planner.episode import Episode
    from p2p_tamp.planner.plan import Planner
    from p2p_tamp.planner.problem import PlanningProblem
    from p2p_tamp.symbolic.bindings import PrimitiveStep


@dataclass(frozen=True)
class Trial:
    problem: str
    status: str
    success: bool
    reason: str
    score: float
    plan_seconds: float
    steps: int


@dataclass(frozen=True)
class SweepResult:
    method: str
    proposer: str
    trials: tuple[Trial, ...]
    reasons: dict[str, int] = field(default_factory=dict)

    @property
    def success_rate(self) -> float:
        return sum(t.success for t in self.trials) / max(1, len(self.trials))

    def to_dict(self) -> dict[str, Any]:
        times = [t.plan_seconds for t in self.trials]
        return {
            "method": self.method,
            "proposer": self.proposer,
            "trials": len(self.trials),
            "successes": sum(t.success for t in self.trials),
            "success_rate": round(self.success_rate, 4),
            "median_plan_seconds": round(statistics.median(times), 3) if times else None,
            "reasons": self.reasons,
            "per_problem": [t.__dict__ for t in self.trials],
        }


_WORKER: dict[str, Any] = {}


def _init(config: PlannerConfig, model_dir: str, threads: int) -> None:
    import torch

    from p2p_tamp.planner.plan import Planner

    die_with_parent()

    torch.set_num_threads(threads)
    _WORKER["planner"] = Planner(config, model_dir)


#: Failure categories of a trial (the issue's counting): no skeleton from any proposer; the
#: optimiser found no acceptable candidate (infeasible, or the planner's timeout); the plan was
#: executed cleanly but the goal does not hold (the model's prediction was wrong); execution
#: failed (two objects interpenetrated, a placement the plan chose and the model judged free,
#: or an object fell); the planner reported an error.
FAILURES: Final = ("proposer", "optimiser", "prediction", "execution", "error")


@dataclass(frozen=True)
class Outcome:
    """One planned and executed episode with how it is counted. reason: the detailed outcome
    (as `p2p sweep` prints it); failure: its category in FAILURES ("" on success)."""

    episode: Episode
    success: bool
    reason: str
    failure: str
    scene_map: SceneMap | None = None  # the map the robot gave the planner

    @property
    def plan(self) -> PlanResult:
        return self.episode.plan


def classify(episode: Episode) -> tuple[bool, str, str]:
    """(success, reason, failure category) of an episode executed after planning: the one
    reading of planner status and execution shared by `p2p sweep` and `p2p evaluate`."""
    plan, execution = episode.plan, episode.execution
    if execution is None:
        failure = {
            PlanStatus.NO_SKELETON: "proposer",
            PlanStatus.INFEASIBLE: "optimiser",
            PlanStatus.TIMEOUT: "optimiser",
        }.get(plan.status, "error")
        return False, plan.status.value, failure
    if execution.success:
        return episode.success, "success" if not plan.message else "success, below threshold", ""
    first = execution.reason.split("; ")[0]
    reason = "execution: " + ("goal not met" if first.startswith("goal not met") else first)
    slipped = any(
        part.startswith("step ") for part in execution.reason.split("; ")
    )  # "step t interpenetrated by …" / "step t: x fell"
    return False, reason, "execution" if slipped else "prediction"


def run_trial(
    planner: Planner,
    path: str | Path,
    *,
    closed_loop: bool = False,
    domain: str | Path | None = None,
    occlusion: str = "",
) -> Outcome:
    """Load the problem at `path` (its domain found beside or above it unless given), plan in a
    fresh world from its scene, execute (open loop, or closed loop re-observing after each
    primitive) and classify the outcome.

    occlusion (the paper's occluded retrieval, drawer scenes): "" none; otherwise the drawer is
    first opened all the way (when it is not) and shut, with the robot watching, so what is in
    it is hidden when planning starts; "remember" then plans with the memory of it (the clouds
    last seen, moved by the model's predictions through those actions), "re-observe" from the
    new observation alone."""
    from p2p_tamp.data.problems import load_problem_scene
    from p2p_tamp.planner.episode import run_episode, witness
    from p2p_tamp.planner.problem import load_planning_problem
    from p2p_tamp.sim.robot import SimRobot

    if occlusion not in OCCLUSIONS:
        raise ValueError(f"occlusion: unknown {occlusion!r}; known: {', '.join(OCCLUSIONS)}")
    problem = load_planning_problem(path, domain)
    with SimRobot(load_problem_scene(path)) as robot:
        memory = None
        if occlusion:
            history = _shut_drawer(problem, robot.world.drawer_opening)
            remembered = witness(planner, problem, robot, history)
            memory = remembered if occlusion == "remember" else None
        episode = run_episode(
            planner,
            problem,
            robot,
            execute_plan=True,
            closed_loop=closed_loop,
            memory=memory,
            truth=robot.truth,
        )
        scene_map = robot.scene_map()
    success, reason, failure = classify(episode)
    return Outcome(episode, success, reason, failure, scene_map)


#: run_trial's occlusion settings.
OCCLUSIONS: Final = ("", "remember", "re-observe")
#: A drawer open this far (m) already shows what is in it.
OPEN_ENOUGH: Final = 0.1


def _shut_drawer(
    problem: PlanningProblem, opening: float
) -> list[tuple[PrimitiveStep, tuple[float, ...]]]:
    """The history of an occluded-retrieval trial: open the drawer all the way unless it is
    (its contents in view), then shut it, each by its parameter's full range."""
    drawers = [n for n, kind in problem.task.objects().items() if kind == "drawer"]
    if not drawers:
        raise ValueError(f"{problem.name}: occluded retrieval needs a drawer scene")
    name = drawers[0]
    history = []
    for action in (("open",) if opening < OPEN_ENOUGH else ()) + ("close",):
        (step,) = problem.bindings.to_primitives(Skeleton((GroundAction(action, (name,)),)))
        history.append((step, tuple(p.high for p in step.parameters)))
    return history


def _trial(path: str, domain: str | Path | None) -> Trial:
    outcome = run_trial(_WORKER["planner"], path, domain=domain)
    plan = outcome.plan
    return Trial(
        plan.problem,
        plan.status.value,
        outcome.success,
        outcome.reason,
        round(plan.score, 4),
        round(plan.seconds.total, 3),
        len(plan.plan),
    )


def sweep(
    problems: Sequence[Path],
    config: PlannerConfig,
    model_dir: str = str(MODELS),
    workers: int = 2,
    stream: TextIO | None = sys.stderr,
    domain: str | Path | None = None,
) -> SweepResult:
    """Run one episode per problem (plan + open-loop execution) and count the outcomes; each
    problem's domain is `domain`, or found beside or above it."""
    if workers < 1:
        raise ValueError(f"workers: must be at least 1, got {workers}")
    if not problems:
        raise ValueError("no problems to sweep")
    bar = ProgressBar(len(problems), f"sweep {config.method}", stream)
    trials: list[Trial] = []
    context = multiprocessing.get_context("spawn")
    threads = max(1, 2 // workers)
    # Not a multiprocessing.Pool: its daemonic workers may not start the symbolic planner's
    # killable child process.
    with ProcessPoolExecutor(workers, context, _init, (config, model_dir, threads)) as pool:
        futures = [pool.submit(_trial, str(p), domain) for p in problems]
        for future in as_completed(futures):
            trial = future.result()
            trials.append(trial)
            bar.update(len(trials), f"{trial.problem}: {trial.reason}")
    trials.sort(key=lambda t: t.problem)
    reasons = dict(Counter(t.reason for t in trials))
    return SweepResult(config.method, config.proposers[0], tuple(trials), reasons)
