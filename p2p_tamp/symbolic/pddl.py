"""PDDL front end: read domain and problem files with unified-planning, with errors that name the file.

unified-planning reports syntax errors through pyparsing (with a line) and semantic errors (unknown
predicate, wrong arity, undefined object, unknown type) as SyntaxError / KeyError text. We parse the
domain on its own first so an error is attributed to the right file, and extract the line number.

PDDL keeps predicates, actions, types and objects in separate namespaces (pddlgym's blocks and hanoi
have a predicate per action, listing the actions allowed; blocks has an object ``robot`` of type
``robot``), and Fast Downward accepts such files. unified-planning refuses a name shared across kinds
unless its environment flag ``error_used_name`` is off; we turn it off. Two elements of one kind
(two actions, two objects) with one name are still refused, and its PDDL writer renames clashing
elements for the planners and maps plans back, so plans use the files' action names.
"""

from __future__ import annotations

import functools
import re
import warnings
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Final

import pyparsing
import unified_planning.model as up_model
from unified_planning.io import PDDLReader
from unified_planning.plans import ActionInstance
from unified_planning.shortcuts import get_environment

from p2p_tamp.symbolic.records import Fact, Goal, GroundAction, SymbolicState
from p2p_tamp.symbolic.writer import problem_pddl

# unified-planning prints a credits banner on first use of an engine; that is not our output.
get_environment().credits_stream = None
# Names may be shared across kinds (a predicate and an action), as in PDDL; see the docstring.
get_environment().error_used_name = False

_LINE_PATTERNS = (re.compile(r"line:\s*(\d+)"), re.compile(r"\(line:(\d+)"))
#: How many known predicates an "unknown predicate" message lists.
_LISTED: Final = 20


class PddlError(ValueError):
    """Bad PDDL input. `str()` is one line naming the file and, where known, the line."""

    def __init__(self, path: Path | str, message: str, line: int | None = None) -> None:
        self.path = Path(path)
        self.line = line
        self.reason = " ".join(message.split())
        where = f"{self.path}:{line}" if line is not None else str(self.path)
        super().__init__(f"{where}: {self.reason}")

    def __reduce__(self) -> tuple[type[PddlError], tuple[Path, str, int | None]]:
        # Raised in sweep / evaluate workers: the default pickling passes only str(self) back.
        return type(self), (self.path, self.reason, self.line)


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
    except UnicodeDecodeError as error:
        line = error.object[: error.start].count(b"\n") + 1
        raise PddlError(
            path, f"not UTF-8 text: byte {error.object[error.start]:#04x}", line
        ) from None


def _without_comments(text: str) -> str:
    """``text`` with each ``;`` comment blanked to the end of its line (offsets and lines kept)."""
    return re.sub(r";[^\n]*", lambda m: " " * len(m.group()), text)


def _line_at(text: str, offset: int) -> int:
    return text.count("\n", 0, offset) + 1


def _unknown_predicate(error: Exception, text: str, known: tuple[str, ...]) -> str | None:
    """A reason naming the unknown predicate if ``error`` is one in a problem, else None.

    unified-planning reports ``(holdng a)`` as "Not able to handle" and a misspelt nullary
    ``(hand-emtpy)`` as an invalid expression, the wording it also uses for an undefined object.
    """
    message = str(error)
    match = re.search(r"Not able to handle: \(\s*([^\s()]+)", message)
    if match is None:
        found = re.search(r"Found invalid expression: ([^\s.()]+)", message)
        line = _line_of(message)
        if found is None or line is None:
            return None
        lines = _without_comments(text).splitlines()
        nullary = re.compile(rf"\(\s*{re.escape(found.group(1))}\s*\)", re.IGNORECASE)
        if line > len(lines) or not nullary.search(lines[line - 1]):
            return None  # an argument: an undefined object indeed
        match = found
    name = match.group(1)
    if name[:1] in (":", "?") or name.lower() in {k.lower() for k in known}:
        return None  # a section or variable out of place, or a known predicate misused
    listed = ", ".join(known[:_LISTED]) + (", ..." if len(known) > _LISTED else "")
    return f"unknown predicate {name!r}; known predicates: {listed}"


def _translate(error: Exception, path: Path, text: str, known: tuple[str, ...] = ()) -> PddlError:
    if isinstance(error, pyparsing.ParseBaseException):
        return PddlError(path, f"syntax error: {error.msg}", error.lineno)
    if isinstance(error, KeyError):
        name = str(error.args[0]) if error.args else "?"
        return PddlError(
            path, f"unknown name {name!r} (undeclared type?)", _line_of_token(text, name)
        )
    # Its hint about the flag is for names shared across kinds, which we allow already.
    message = re.sub(r" Different elements of a problem can .* is disabled\.", "", str(error))
    unknown = _unknown_predicate(error, text, known) if known else None
    if unknown is not None:
        return PddlError(path, unknown, _line_of(message))
    message = message.replace("Not able to handle:", "unknown predicate or malformed expression")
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

    def with_goal(self, goal: Goal) -> PddlTask:
        """This task with `goal` instead of its own (in memory; `problem_path` still names the
        file it came from). ValueError naming the fact for an unknown predicate or object, a
        wrong arity or an argument of the wrong type."""
        if not goal.facts:
            raise ValueError("the goal has no facts")
        problem = self.problem.clone()
        problem.clear_goals()
        for fact in sorted(goal.facts):
            problem.add_goal(_fluent_exp(problem, fact, "goal"))
        return replace(self, problem=problem)

    def with_initial_state(self, state: SymbolicState) -> PddlTask:
        """This task with `state` as its :init (closed world), in memory: the model parsing
        :meth:`to_pddl`'s text would give (facts in sorted order), without parsing the domain
        again (≈ 0.3 s a parse). `problem_path` still names the file it came from. ValueError
        naming the fact as for `with_goal`."""
        problem = self.problem.clone()
        # unified-planning 1.3 hands out its own dict: emptied, the init is rebuilt in the
        # order a parse would give (tests/symbolic check the written PDDL is the same).
        problem.explicit_initial_values.clear()
        for fact in sorted(state.facts):
            problem.set_initial_value(_fluent_exp(problem, fact, "init"), True)
        return replace(self, problem=problem)

    @property
    def domain_name(self) -> str:
        return _checked_domain(self.domain_path, _read_text(self.domain_path))[0]

    def to_pddl(self, comment: str = "") -> str:
        """The problem as PDDL text: its objects, its :init as it is now and its goal."""
        return problem_pddl(
            self.name,
            self.domain_name,
            self.objects(),
            self.initial_state().facts,
            self.goal(),
            comment,
        )


def _fluent_exp(problem: up_model.Problem, fact: Fact, where: str) -> up_model.FNode:
    """The ground fluent expression of `fact`; ValueError naming it (`where`: goal, init) for an
    unknown predicate or object, a wrong arity or an argument of the wrong type."""
    if not problem.has_fluent(fact.predicate):
        known = ", ".join(f.name for f in problem.fluents)
        raise ValueError(f"{where} {fact}: unknown predicate; known: {known}")
    fluent = problem.fluent(fact.predicate)
    if fluent.arity != len(fact.args):
        raise ValueError(f"{where} {fact}: {fluent.name} takes {fluent.arity} arguments")
    args = []
    for arg, param in zip(fact.args, fluent.signature, strict=True):
        if not problem.has_object(arg):
            raise ValueError(f"{where} {fact}: unknown object {arg!r}")
        obj = problem.object(arg)
        if not param.type.is_compatible(obj.type):
            raise ValueError(f"{where} {fact}: {arg} is not a {param.type.name}")
        args.append(obj)
    return fluent(*args)


def _conjunct_facts(expr: up_model.FNode, path: Path) -> list[Fact]:
    if expr.is_and():
        return [f for arg in expr.args for f in _conjunct_facts(arg, path)]
    if expr.is_fluent_exp():
        return [Fact(expr.fluent().name, tuple(str(a) for a in expr.args))]
    raise PddlError(path, f"goal {expr} is not a conjunction of positive facts")


def _parse(
    path: Path, domain_text: str, problem_text: str | None = None, known: tuple[str, ...] = ()
) -> up_model.Problem:
    """Parse a domain, or a domain and a problem; PddlError names ``path`` (the file that is
    to blame: a problem's domain has been checked on its own) and the line. ``known``: the
    domain's predicates, for the message about an unknown one."""
    try:
        with warnings.catch_warnings():  # the names shared across kinds, which PDDL allows
            warnings.filterwarnings("ignore", message="Name .* already defined")
            if problem_text is None:
                return PDDLReader().parse_problem_string(domain_text)
            return PDDLReader().parse_problem_string(domain_text, problem_text)
    except Exception as error:  # unified-planning raises many types; all mean bad input here
        if problem_text is None:
            raise _translate(error, path, domain_text) from None
        raise _translate(error, path, problem_text, known) from None


@functools.lru_cache(maxsize=16)
def _checked_domain(domain_path: Path, text: str) -> tuple[str, tuple[str, ...]]:
    """Parse a domain text once (a parse costs ~0.3 s): its name and predicate names."""
    domain = _parse(domain_path, text)
    return str(domain.name), tuple(f.name for f in domain.fluents)


def parse_domain(domain_path: Path | str) -> up_model.Problem:
    """Parse a domain file alone (no objects, no init); PddlError names the file and line."""
    path = Path(domain_path)
    return _parse(path, _read_text(path))


def _check_domain_name(domain: str, domain_path: Path, path: Path, text: str) -> None:
    """PddlError unless the problem's ``(:domain ...)`` names the domain file's domain."""
    match = re.search(r"\(\s*:domain\s+([^\s()]+)", _without_comments(text), re.IGNORECASE)
    if match is None or match.group(1).lower() == domain.lower():
        return  # a missing (:domain ...) is the parser's to report
    raise PddlError(
        path,
        f"problem is for domain {match.group(1)!r}, but {domain_path.name} defines domain "
        f"{domain!r}",
        _line_at(text, match.start(1)),
    )


def load_task(domain_path: Path | str, problem_path: Path | str) -> PddlTask:
    """Parse a domain and a problem; PddlError names the offending file and line."""
    domain_path, problem_path = Path(domain_path), Path(problem_path)
    domain_text = _read_text(domain_path)
    domain_name, predicates = _checked_domain(domain_path, domain_text)
    problem_text = _read_text(problem_path)
    _check_domain_name(domain_name, domain_path, problem_path, problem_text)
    problem = _parse(problem_path, domain_text, problem_text, predicates)
    return PddlTask(domain_path, problem_path, problem)
