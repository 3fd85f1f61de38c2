"""A planning problem as the planner takes it: the PDDL task (goal, objects, static facts) and
its bindings, nothing of the world. The planner never reads the task's geometric `:init` facts
(on, inside, blocking, opened, closed): it detects them from an observation."""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from p2p_tamp.detect.state import type_masks
from p2p_tamp.shipped import shipped_domain
from p2p_tamp.symbolic.bindings import Bindings, bindings_path_for, load_bindings
from p2p_tamp.symbolic.facts import FACT_DEFINITIONS, tracked_facts
from p2p_tamp.symbolic.pddl import PddlError, PddlTask, load_task
from p2p_tamp.symbolic.records import Fact, Goal


@dataclass(frozen=True, eq=False)
class PlanningProblem:
    task: PddlTask
    bindings: Bindings

    @property
    def name(self) -> str:
        return self.task.name

    def static_facts(self) -> frozenset[Fact]:
        """The :init facts that are not perceived (hand-empty, container, a domain's own
        bookkeeping): clouds cannot show them, the robot knows them; from here on they follow
        the plan's symbolic effects (`PlanResult.tracked`)."""
        return tracked_facts(self.task.initial_state().facts)

    def true_geometric_facts(self) -> frozenset[Fact]:
        """The :init facts that are geometry (for comparing detection, never for planning)."""
        return frozenset(
            f for f in self.task.initial_state().facts if f.predicate in FACT_DEFINITIONS
        )

    def types_of(self, names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
        """(M,) bool movable and drawer masks for segment `names`, from the object types."""
        return type_masks(names, self.task.objects())

    def with_goal(self, goal: Goal) -> PlanningProblem:
        """This problem with another goal (e.g. one parsed from the user's words)."""
        return replace(self, task=self.task.with_goal(goal))


def find_domain(problem_path: Path, domain_name: str) -> Path:
    """`domains/<name>.pddl` in the problem's folder or the nearest parent that has one, else
    the shipped domain of that name."""
    for folder in (problem_path.resolve().parent, *problem_path.resolve().parents):
        candidate = folder / "domains" / f"{domain_name}.pddl"
        if candidate.exists():
            return candidate
    shipped = shipped_domain(domain_name)
    if shipped is not None:
        return shipped
    raise PddlError(
        problem_path,
        f"no domains/{domain_name}.pddl beside it or above, and no shipped domain "
        f"{domain_name!r}; pass --domain",
    )


def domain_name_of(problem_path: Path) -> str:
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
    """The task and bindings of a problem `.pddl` (the domain found beside or above it, or
    shipped, unless given)."""
    problem_path = Path(problem_path)
    domain = (
        Path(domain_path)
        if domain_path is not None
        else find_domain(problem_path, domain_name_of(problem_path))
    )
    task = load_task(domain, problem_path)
    bindings = load_bindings(bindings_path_for(domain), task.problem)
    return PlanningProblem(task, bindings)
