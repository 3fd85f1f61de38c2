"""A sweep: plan and execute every shipped test problem of a family and size with one method and
proposer, in worker processes (one PyBullet client and one model each), and count outcomes.

Failure reasons are counted as the planner and execution report them: no skeleton, infeasible
(every candidate violated a constraint), timeout, below threshold (executed anyway), execution
failed (goal not met, fell, interpenetrated).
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
from typing import Any, TextIO

from p2p_tamp.planner.plan import PlannerConfig
from p2p_tamp.progress import ProgressBar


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

    torch.set_num_threads(threads)
    _WORKER["planner"] = Planner(config, model_dir)


def _trial(path: str) -> Trial:
    from p2p_tamp.planner.episode import run_episode
    from p2p_tamp.planner.problem import load_planning_problem
    from p2p_tamp.sim.world import World

    planner = _WORKER["planner"]
    problem = load_planning_problem(path)
    with World(problem.scene) as world:
        episode = run_episode(planner, problem, world, execute_plan=True)
    plan, execution = episode.plan, episode.execution
    if execution is None:
        reason = plan.status.value
    elif execution.success:
        reason = "success" if not plan.message else "success, below threshold"
    else:
        first = execution.reason.split("; ")[0]
        reason = "execution: " + ("goal not met" if first.startswith("goal not met") else first)
    return Trial(
        problem.name,
        plan.status.value,
        episode.success and execution is not None,
        reason,
        round(plan.score, 4),
        round(plan.seconds.total, 3),
        len(plan.plan),
    )


def sweep(
    problems: Sequence[Path],
    config: PlannerConfig,
    model_dir: str = "learned_models",
    workers: int = 2,
    stream: TextIO | None = sys.stderr,
) -> SweepResult:
    """Run one episode per problem (plan + open-loop execution) and count the outcomes."""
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
        futures = [pool.submit(_trial, str(p)) for p in problems]
        for future in as_completed(futures):
            trial = future.result()
            trials.append(trial)
            bar.update(len(trials), f"{trial.problem}: {trial.reason}")
    trials.sort(key=lambda t: t.problem)
    reasons = dict(Counter(t.reason for t in trials))
    return SweepResult(config.method, config.proposers[0], tuple(trials), reasons)
