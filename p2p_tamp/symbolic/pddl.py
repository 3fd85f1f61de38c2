"""PDDL front end: read domain and problem files with unified-planning, with errors that name the file.

unified-planning reports syntax errors through pyparsing (with a line) and semantic errors (unknown
predicate, wrong arity, undefined object, unknown type) as SyntaxError / KeyError text. We parse the
domain on its own first so an error is attributed to the right file, and extract the line number.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import pyparsing
import unified_planning.model as up_model
from unified_planning.io import PDDLReader
from unified_planning.plans import ActionInstance
from unified_planning.shortcuts import get_environment

from p2p_tamp.symbolic.records import Fact, Goal, GroundAction, SymbolicState

# unified-planning prints a credits banner on first use of an engine; that is not our output.
get_environment().credits_stream = None

_LINE_PATTERNS = (re.compile(r"line:\s*(\d+)"), re.compile(r"\(line:(\d+)"))


class PddlError(ValueError):
    """Bad PDDL input. `str()` is one line naming the file and, where known, the line."""

    def __init__(self, path: Path | str, message: str, line: int | None = None) -> None:
        self.path = Path(path)
        self.line = line
        self.reason = " ".join(message.split())
        where = f"{self.path}:{line}" if line is not None else str(self.path)
        super().__init__(f"{where}: {self.reason}")


def _line_of(message: str) -> int | None:
    for pattern in _LINE_PATTERNS:
        match = pattern.search(message)
        if match:
            return int(match.group(1))
    return None


def _line_of_token(text: str, token: str) -> int | None:
    """First line of `text` where `token` appears as a whole word (for errors that give no line)."""
    pattern = re.compile(rf"(?<![\w-]){re.escape(token)}(?![\w-])")
    for number, line in enumerate(text.splitlines(), start=1):
        if pattern.search(line.split(";", 1)[0]):
            return number
    return None


def _read_text(path: Path) -> str:
    try:
        return path.read_text()
    except FileNotFoundError:
        raise PddlError(path, "file not found") from None
    except OSError as error:
        raise PddlError(path, f"cannot read file: {error.strerror}") from None


def _translate(error: Exception, path: Path, text: str) -> PddlError:
    if isinstance(error, pyparsing.ParseBaseException):
        return PddlError(path, f"syntax error: {error.msg}", error.lineno)
    if isinstance(error, KeyError):
        name = str(error.args[0]) if error.args else "?"
        return PddlError(
            path, f"unknown name {name!r} (undeclared type?)", _line_of_token(text, name)
        )
    message = str(error).replace("Not able to handle:", "unknown predicate or malformed expression")
    message = message.replace("Found invalid expression:", "undefined object or variable")
    reason = re.sub(r"\s*(Error )?[Ff]rom line:.*$|\s*found at line:.*$", "", message, flags=re.S)
    reason = re.sub(r"^\w*Error\('(.*)'\)$", r"\1", reason.strip())
    return PddlError(path, reason or type(error).__name__, _line_of(message))


@dataclass(frozen=True)
class PddlTask:
    """A parsed domain + problem. `problem` is unified-planning's model; the paths are kept for
    tools (pddlgym, external planners) that read files."""

    domain_path: Path
    problem_path: Path
    problem: up_model.Problem

    @property
    def name(self) -> str:
        return str(self.problem.name)

    def initial_state(self) -> SymbolicState:
        """The closed-world initial state: every fluent explicitly or implicitly true at init."""
        facts = set()
        for fluent_exp, value in self.problem.explicit_initial_values.items():
            if value.is_true():
                name = fluent_exp.fluent().name
                args = tuple(str(a) for a in fluent_exp.args)
                facts.add(Fact(name, args))
        return SymbolicState(frozenset(facts))

    def goal(self) -> Goal:
        """The goal as a conjunction of facts; raises PddlError for goals that are not one."""
        facts: list[Fact] = []
        for goal in self.problem.goals:
            facts.extend(_conjunct_facts(goal, self.problem_path))
        return Goal.of(facts)

    def objects(self) -> dict[str, str]:
        """Object name -> type name."""
        return {str(o.name): o.type.name for o in self.problem.all_objects}

    def action_instance(self, action: GroundAction) -> ActionInstance:
        """The unified-planning action instance for a ground action (ValueError if unknown)."""
        if not self.problem.has_action(action.name):
            known = ", ".join(a.name for a in self.problem.actions)
            raise ValueError(f"unknown action {action.name!r}; known: {known}")
        up_action = self.problem.action(action.name)
        if len(up_action.parameters) != len(action.args):
            raise ValueError(
                f"{action}: {action.name} takes {len(up_action.parameters)} arguments, "
                f"got {len(action.args)}"
            )
        objects = []
        for arg in action.args:
            if not self.problem.has_object(arg):
                raise ValueError(f"{action}: unknown object {arg!r}")
            objects.append(self.problem.object(arg))
        return ActionInstance(up_action, tuple(objects))


def _conjunct_facts(expr: up_model.FNode, path: Path) -> list[Fact]:
    if expr.is_and():
        return [f for arg in expr.args for f in _conjunct_facts(arg, path)]
    if expr.is_fluent_exp():
        return [Fact(expr.fluent().name, tuple(str(a) for a in expr.args))]
    raise PddlError(path, f"goal {expr} is not a conjunction of positive facts")


def parse_domain(domain_path: Path | str) -> up_model.Problem:
    """Parse a domain file alone (no objects, no init); PddlError names the file and line."""
    path = Path(domain_path)
    text = _read_text(path)
    try:
        return PDDLReader().parse_problem_string(text)
    except Exception as error:  # unified-planning raises many types; all mean bad input here
        raise _translate(error, path, text) from None


def load_task(domain_path: Path | str, problem_path: Path | str) -> PddlTask:
    """Parse a domain and a problem; PddlError names the offending file and line."""
    domain_path, problem_path = Path(domain_path), Path(problem_path)
    parse_domain(domain_path)
    domain_text = _read_text(domain_path)
    problem_text = _read_text(problem_path)
    try:
        problem = PDDLReader().parse_problem_string(domain_text, problem_text)
    except Exception as error:
        raise _translate(error, problem_path, problem_text) from None
    return PddlTask(domain_path, problem_path, problem)
