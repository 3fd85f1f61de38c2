"""`p2p bench observations`: the simulator's observation written as files (`p2p observe`, both
forms) and read back plans as the simulator path does: the same skeleton, parameters within
1e-6, the same predicted score, on the first shipped test problems of every family."""

from __future__ import annotations

import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TextIO

from p2p_tamp.data.problems import load_problem_scene
from p2p_tamp.perception.observation import load_observation, save_observation
from p2p_tamp.planner.plan import Planner
from p2p_tamp.planner.problem import load_planning_problem
from p2p_tamp.planner.records import PlanResult
from p2p_tamp.progress import ProgressBar
from p2p_tamp.sim.robot import SimRobot

#: Parameters (m) and scores closer than this are the same.
TOLERANCE = 1e-6
FORMS = ("clouds", "raw")


def same_plan(a: PlanResult, b: PlanResult) -> bool:
    """The same status, steps (primitive, object, target, parameters within TOLERANCE),
    predicted score and detected facts."""
    if (a.status, a.complete, len(a.plan)) != (b.status, b.complete, len(b.plan)):
        return False
    for x, y in zip(a.plan, b.plan, strict=True):
        if (x.primitive, x.object, x.target, len(x.params)) != (
            y.primitive,
            y.object,
            y.target,
            len(y.params),
        ):
            return False
        if any(abs(u - v) > TOLERANCE for u, v in zip(x.params, y.params, strict=True)):
            return False
    return abs(a.score - b.score) <= TOLERANCE and a.detected == b.detected


def round_trip(
    planner: Planner, problems: Sequence[Path], stream: TextIO | None = sys.stderr
) -> dict[str, Any]:
    """Per problem: the simulator path's status and, per form, whether the plan from the saved
    files is the same (`same_plan`)."""
    rows = []
    bar = ProgressBar(len(problems), "round trip", stream)
    for n, path in enumerate(problems, 1):
        problem = load_planning_problem(path)
        with SimRobot(load_problem_scene(path)) as robot, tempfile.TemporaryDirectory() as tmp:
            direct = planner.plan(problem, robot.observe())
            save_observation(robot.observe_clouds(), Path(tmp, "clouds"))
            save_observation(robot.observe(), Path(tmp, "raw"))
            same = {
                form: same_plan(direct, planner.plan(problem, load_observation(Path(tmp, form))))
                for form in FORMS
            }
        rows.append({"problem": path.stem, "status": direct.status.value, **same})
        bar.update(n, path.stem)
    return {
        "identical": {form: sum(bool(r[form]) for r in rows) for form in FORMS},
        "problems": rows,
    }
