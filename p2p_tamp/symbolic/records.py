"""Frozen records of the symbolic layer: facts, goals, states, ground actions, skeletons."""

from __future__ import annotations

import enum
import re
from collections.abc import Iterable
from dataclasses import dataclass

_CALL = re.compile(r"^\s*\(?\s*([A-Za-z][\w-]*)\s*[\s(]\s*([^()]*?)\s*\)?\s*\)?\s*$")


def _split_call(text: str) -> tuple[str, tuple[str, ...]]:
    """Parse "On(cup_1, shelf)", "(on cup_1 shelf)" or "hand-empty" into a name and arguments."""
    stripped = text.strip()
    if re.fullmatch(r"\(?\s*[A-Za-z][\w-]*\s*\)?", stripped):
        return stripped.strip("() ").lower(), ()
    match = _CALL.match(stripped)
    if match is None:
        raise ValueError(f"cannot read {text!r} as name(arg, ...) or (name arg ...)")
    args = tuple(a for a in re.split(r"[\s,]+", match.group(2)) if a)
    return match.group(1).lower(), args


@dataclass(frozen=True, order=True)
class Fact:
    """A ground predicate asserted true, e.g. Fact("on", ("cup_1", "shelf_low"))."""

    predicate: str
    args: tuple[str, ...] = ()

    @classmethod
    def parse(cls, text: str) -> Fact:
        """Read "On(cup_1, shelf)" (paper/LLM style) or "(on cup_1 shelf)" (PDDL style)."""
        name, args = _split_call(text)
        return cls(name, args)

    def pddl(self) -> str:
        return "(" + " ".join((self.predicate, *self.args)) + ")"

    def __str__(self) -> str:
        return f"{self.predicate}({', '.join(self.args)})"


@dataclass(frozen=True)
class Goal:
    """A conjunction of facts that must all hold."""

    facts: frozenset[Fact]

    @classmethod
    def of(cls, facts: Iterable[Fact]) -> Goal:
        return cls(frozenset(facts))

    def satisfied_by(self, state: SymbolicState) -> bool:
        return self.facts <= state.facts

    def __str__(self) -> str:
        return " ∧ ".join(str(f) for f in sorted(self.facts))


@dataclass(frozen=True)
class SymbolicState:
    """A closed-world symbolic state: the facts that hold; every other ground predicate is false."""

    facts: frozenset[Fact]

    def holds(self, fact: Fact) -> bool:
        return fact in self.facts


@dataclass(frozen=True, order=True)
class GroundAction:
    """A PDDL action applied to objects, e.g. GroundAction("pick", ("cup_1", "shelf_low"))."""

    name: str
    args: tuple[str, ...] = ()

    @classmethod
    def parse(cls, text: str) -> GroundAction:
        name, args = _split_call(text)
        return cls(name, args)

    def pddl(self) -> str:
        return "(" + " ".join((self.name, *self.args)) + ")"

    def __str__(self) -> str:
        return f"{self.name}({', '.join(self.args)})"


@dataclass(frozen=True)
class Skeleton:
    """A task plan: a sequence of ground PDDL actions, before continuous parameters are chosen."""

    actions: tuple[GroundAction, ...]

    def __len__(self) -> int:
        return len(self.actions)

    def __str__(self) -> str:
        return " → ".join(str(a) for a in self.actions)


class PlanStatus(enum.Enum):
    """Outcome of a planning call, symbolic (`symbolic.planning.solve`) or from point clouds
    (`planner.Planner.plan`, which adds NO_SKELETON)."""

    SOLVED = "solved"
    INFEASIBLE = "infeasible"  # no plan (or no skeleton had a feasible, good enough candidate)
    TIMEOUT = "timeout"
    NO_SKELETON = "no-skeleton"  # no proposer found a skeleton within the depth
    ERROR = "error"


@dataclass(frozen=True)
class SymbolicPlanResult:
    """What a symbolic planner returned, with the plan validator's verdict."""

    status: PlanStatus
    planner: str
    skeleton: Skeleton | None
    valid: bool | None  # None when there is no plan to validate
    seconds: float
    message: str = ""
