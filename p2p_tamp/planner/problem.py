"""A benchmark problem as the planner takes it: the PDDL task (goal, objects, static facts),
its bindings and its simulator scene. The planner never reads the problem's geometric `:init`
facts (on, inside, blocking, opened, closed): it detects them from the clouds."""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from p2p_tamp.data.problems import load_problem_scene
from p2p_tamp.sim.environment import EnvPart, environment_parts
from p2p_tamp.sim.scene import Scene
from p2p_tamp.symbolic.bindings import Bindings, bindings_path_for, load_bindings
from p2p_tamp.symbolic.facts import FACT_DEFINITIONS
from p2p_tamp.symbolic.pddl import PddlError, PddlTask, load_task
from p2p_tamp.symbolic.records import Fact, Goal, SymbolicState
from p2p_tamp.symbolic.writer import problem_pddl

#: A cloud whose lowest point is this close to a map surface's top rests on it (m).
SUPPORT_GAP = 0.02


@dataclass(frozen=True, eq=False)
class PlanningProblem:
    task: PddlTask
    bindings: Bindings
    scene: Scene

    @property
    def name(self) -> str:
        return self.task.name

    def static_facts(self) -> frozenset[Fact]:
        """The :init facts that are not geometry (hand-empty, container): clouds cannot show
        them, the robot knows them."""
        return frozenset(
            f for f in self.task.initial_state().facts if f.predicate not in FACT_DEFINITIONS
        )

    def true_geometric_facts(self) -> frozenset[Fact]:
        """The :init facts that are geometry (for comparing detection, never for planning)."""
        return frozenset(
            f for f in self.task.initial_state().facts if f.predicate in FACT_DEFINITIONS
        )

    def types_of(self, names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
        """(M,) bool movable and drawer masks for segment `names`, from the object types."""
        types = self.task.objects()
        movable = np.array([types.get(n) == "movable" for n in names])
        drawers = np.array([types.get(n) == "drawer" for n in names])
        return movable, drawers

    def map_support_facts(
        self, names: tuple[str, ...], points: np.ndarray, present: np.ndarray, facts: set[Fact]
    ) -> set[Fact]:
        """on(x, s) for surfaces s of the map that the camera does not segment (the table in the
        largest scenes): a present movable object with no detected support whose cloud's bottom
        lies within SUPPORT_GAP of s's top and whose centre is over s's footprint."""
        supported = {f.args[0] for f in facts if f.predicate in ("on", "inside")}
        movable, _ = self.types_of(names)
        out: set[Fact] = set()
        for part in environment_parts(self.scene.environment):
            if part.cls not in ("table", "shelf"):
                continue
            top = part.origin[2] + part.size[2] / 2
            lo, hi = footprint(part)
            for i, name in enumerate(names):
                if not (present[i] and movable[i]) or name in supported:
                    continue
                centre = (points[i].max(0) + points[i].min(0)) / 2
                near = abs(float(points[i, :, 2].min()) - top) <= SUPPORT_GAP
                if near and np.all(centre[:2] >= lo) and np.all(centre[:2] <= hi):
                    out.add(Fact("on", (name, part.name)))
        return out

    def hidden_object_facts(
        self, names: tuple[str, ...], present: np.ndarray, facts: set[Fact]
    ) -> set[Fact]:
        """inside(x, d) and hidden(x) for each movable object of the problem that no cloud shows,
        when exactly one drawer is detected (closed, or opened too little to show its back): the
        only place a named object can be out of sight. A prior of the planner (what the robot
        last saw), not a detection; a plan that needs x is made up to the step that opens the
        drawer (further) and continued once x is seen."""
        drawers = {f.args[0] for f in facts if f.predicate in ("closed", "opened")}
        if len(drawers) != 1:
            return set()
        (drawer,) = drawers
        visible = {n for n, ok in zip(names, present, strict=True) if ok}
        movable = [n for n, t in self.task.objects().items() if t == "movable"]
        hidden = [n for n in movable if n not in visible]
        return {Fact("inside", (n, drawer)) for n in hidden} | {
            Fact("hidden", (n,)) for n in hidden
        }

    def with_goal(self, goal: Goal) -> PlanningProblem:
        """This problem with another goal (e.g. one parsed from the user's words)."""
        return replace(self, task=self.task.with_goal(goal))

    def fixed_centres(self) -> dict[str, tuple[float, float, float]]:
        """Centres of the scene's static environment parts (the map: the bin is not observed)."""
        return {p.name: p.origin for p in environment_parts(self.scene.environment)}

    def shelf_footprints(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """xy lower and upper corners (world, m) of the map's shelf boards."""
        parts = environment_parts(self.scene.environment)
        return {part.name: footprint(part) for part in parts if part.cls == "shelf"}


def footprint(part: EnvPart) -> tuple[np.ndarray, np.ndarray]:
    """xy lower and upper corners (world, m) of a map part's bounding box."""
    half = np.divide(part.size[:2], 2)
    return np.subtract(part.origin[:2], half), np.add(part.origin[:2], half)


def find_domain(problem_path: Path, domain_name: str) -> Path:
    """`domains/<name>.pddl` in the problem's folder or the nearest parent that has one."""
    for folder in (problem_path.resolve().parent, *problem_path.resolve().parents):
        candidate = folder / "domains" / f"{domain_name}.pddl"
        if candidate.exists():
            return candidate
    raise PddlError(
        problem_path, f"no domains/{domain_name}.pddl beside it or above; pass --domain"
    )


def _domain_name(problem_path: Path) -> str:
    try:
        text = problem_path.read_text()
    except FileNotFoundError:
        raise PddlError(problem_path, "file not found") from None
    match = re.search(r"\(:domain\s+([^\s)]+)\s*\)", text, re.IGNORECASE)
    if match is None:
        raise PddlError(problem_path, "no (:domain NAME) in the problem")
    return match.group(1).lower()


def load_planning_problem(
    problem_path: Path | str, domain_path: Path | str | None = None
) -> PlanningProblem:
    """The task, bindings and scene of a benchmark problem (`x.pddl` with `x.scene.json`)."""
    problem_path = Path(problem_path)
    domain = (
        Path(domain_path)
        if domain_path is not None
        else find_domain(problem_path, _domain_name(problem_path))
    )
    task = load_task(domain, problem_path)
    bindings = load_bindings(bindings_path_for(domain), task.problem)
    return PlanningProblem(task, bindings, load_problem_scene(problem_path))


def with_initial_state(task: PddlTask, state: SymbolicState, folder: Path) -> PddlTask:
    """The task with `state` as its :init, written as PDDL into `folder` (file-based tools such
    as pddlgym read it from there)."""
    objects = task.objects()
    domain = _domain_name(task.problem_path)
    text = problem_pddl(task.name, domain, objects, state.facts, task.goal(), "init: detected")
    path = folder / f"{task.name}.detected.pddl"
    path.write_text(text)
    return task.with_initial_state(state, path)
