"""Reading the LLM's answers as data, never as code.

An answer is "Goals: [...]" or "Plans: [...]": the bracketed list after the label is read with
`ast.literal_eval` (literals only: nothing in it is ever called or evaluated). Tolerated, since
models write all of these: code fences, prose before and after, a bold label, a flat list (one
goal or plan) or a list of lists, calls left unquoted ([Pick(cup_1, table), ...]), a newline
inside a quoted item (as in the paper's own fourth example), a JSON object {"Plans": [...]}, and
no list at all but one item per line ("1. Pick(cup_1, table)"; groups apart by blank lines or
headers such as "Plan 2:"). Items are read as "Pick(cup_1, table)" (paper style),
"(pick cup_1 table)" (PDDL) or "pick cup_1 table", with missing closing parentheses restored
("On(object_1, shelf", as in the paper's examples).

Whatever the answer's shape cannot be read from raises AnswerError with a one-line reason; an
item that cannot be read raises it too, from `read_fact` / `read_action`, so that a caller can
drop that candidate alone.
"""

from __future__ import annotations

import ast
import re
from typing import Final

from p2p_tamp.symbolic.records import Fact, GroundAction

#: Longer answers are refused unread (a runaway generation, not a plan).
MAX_CHARS: Final = 100_000

_FENCE = re.compile(r"^\s*```[\w+-]*\s*$", re.MULTILINE)
_BULLET = re.compile(r"^\s*(?:[-*•]|\d+\s*[.):]|step\s*\d+\s*[.):])\s*", re.IGNORECASE)
_CALL_LINE = re.compile(
    r"^(?:[A-Za-z][\w-]*\s*\([^()]*\)?|\(\s*[A-Za-z][\w-]*(?:\s+[^\s()]+)*\s*\)?)\s*[.;,]?$"
)
_ENDS = re.compile(r"^[\s'\"`]+|[\s'\"`.;,]+$")
_IDENT = re.compile(r"[A-Za-z_][\w-]*")

Lists = tuple[tuple[str, ...], ...]


class AnswerError(ValueError):
    """An answer (or one item of it) that cannot be read; `str()` is one line saying why."""


def parse_goals(text: str) -> Lists:
    """The goals of a "Goals: ..." answer, each a tuple of fact strings, in the model's order."""
    return parse_lists(text, "Goals")


def parse_plans(text: str) -> Lists:
    """The plans of a "Plans: ..." answer, each a tuple of action strings, in the model's order."""
    return parse_lists(text, "Plans")


def parse_lists(text: str, label: str) -> Lists:
    """The list of lists of strings after `label:` in `text` (a flat list is one list)."""
    if len(text) > MAX_CHARS:
        raise AnswerError(f"answer of {len(text)} characters, more than {MAX_CHARS}")
    body = _FENCE.sub("", text)
    if not body.strip():
        raise AnswerError(f"empty answer, expected '{label}: [...]'")
    starts = [m.end() for m in re.finditer(rf"\b{label}[\"']?\s*\**\s*:", body, re.IGNORECASE)]
    if not starts and body.lstrip().startswith("{"):
        return _shape(_literal(body.strip(), label), label)  # a JSON object {"Plans": [...]}
    for start in starts or [0]:
        bracket = body.find("[", start)
        if bracket < 0:
            continue
        return _shape(_literal(_bracketed(body, bracket, label), label), label)
    groups = _line_groups(body[starts[0] :] if starts else body)
    if groups:
        return groups
    raise AnswerError(
        f"no list after '{label}:'" if starts else f"no '{label}:' list in the answer"
    )


def _string_end(text: str, start: int) -> int:
    """Index just past the quoted string opening at `start` (len(text) if it never closes)."""
    quote, i = text[start], start + 1
    while i < len(text):
        if text[i] == "\\":
            i += 2
            continue
        if text[i] == quote:
            return i + 1
        i += 1
    return len(text)


def _bracketed(text: str, start: int, label: str) -> str:
    """The balanced [...] opening at `start`, quotes respected."""
    depth, i = 0, start
    while i < len(text):
        char = text[i]
        if char in "'\"":
            i = _string_end(text, i)
            continue
        if char in "[{":
            depth += 1
        elif char in "]}":
            depth -= 1
            if depth == 0:
                return text[start : i + 1]
        i += 1
    raise AnswerError(f"the list after '{label}:' never closes (answer cut off?)")


def _matching_paren(text: str, start: int) -> int:
    """Index just past the ")" closing the "(" at `start`, or -1."""
    depth, i = 0, start
    while i < len(text):
        char = text[i]
        if char in "'\"":
            i = _string_end(text, i)
            continue
        if char == "(":
            depth += 1
        elif char == ")":
            depth -= 1
            if depth == 0:
                return i + 1
        elif char in "[]":
            return -1
        i += 1
    return -1


def _as_literal_source(text: str) -> str:
    """`text` with newlines inside quoted items turned into spaces and bare calls quoted, so
    that "[Pick(cup_1, table), (place cup_1 shelf)]" reads as a list of two strings."""
    out: list[str] = []
    i = 0
    while i < len(text):
        char = text[i]
        if char in "'\"":
            end = _string_end(text, i)
            out.append(text[i:end].replace("\r", " ").replace("\n", " "))
            i = end
            continue
        ident = _IDENT.match(text, i) if char.isalpha() or char == "_" else None
        paren = i if char == "(" else -1
        if ident is not None:
            after = ident.end()
            while after < len(text) and text[after] in " \t":
                after += 1
            paren = after if after < len(text) and text[after] == "(" else -1
            if paren < 0:
                out.append(ident.group())  # a bare word (True, None, ...): literal_eval judges
                i = ident.end()
                continue
        if paren >= 0:
            end = _matching_paren(text, paren)
            if end > 0:
                out.append(repr(text[i:end]))
                i = end
                continue
        out.append(char)
        i += 1
    return "".join(out)


def _literal(source: str, label: str) -> object:
    try:
        return ast.literal_eval(_as_literal_source(source))
    except (SyntaxError, ValueError, TypeError, MemoryError, RecursionError) as error:
        reason = " ".join(str(error).split()) or type(error).__name__
        raise AnswerError(f"the list after '{label}:' is not a list literal ({reason})") from None


def _shape(value: object, label: str) -> Lists:
    if isinstance(value, dict):
        found = [v for k, v in value.items() if isinstance(k, str) and k.lower() == label.lower()]
        if not found:
            raise AnswerError(f"the object in the answer has no {label!r} key")
        value = found[0]
    if not isinstance(value, list | tuple):
        raise AnswerError(f"expected a list after '{label}:', got {type(value).__name__}")
    if not value:
        raise AnswerError(f"the list after '{label}:' is empty")
    if all(isinstance(item, str) for item in value):
        return (tuple(value),)
    if all(isinstance(item, list | tuple) for item in value):
        for k, inner in enumerate(value, start=1):
            if not all(isinstance(item, str) for item in inner):
                raise AnswerError(f"item {k} of the list after '{label}:' is not a list of strings")
        return tuple(tuple(inner) for inner in value)
    raise AnswerError(f"the list after '{label}:' mixes strings and lists (or holds non-strings)")


def _line_groups(text: str) -> Lists:
    """One item per line, consecutive item lines forming one list."""
    groups: list[tuple[str, ...]] = []
    current: list[str] = []
    for line in text.splitlines():
        item = _BULLET.sub("", line).strip().strip("'\"`").strip()
        if item and _CALL_LINE.match(item):
            current.append(item)
        elif current:
            groups.append(tuple(current))
            current = []
    if current:
        groups.append(tuple(current))
    return tuple(groups)


def _normalised(item: str, what: str) -> str:
    text = _ENDS.sub("", item)
    if not text:
        raise AnswerError(f"empty {what}")
    missing = text.count("(") - text.count(")")
    if missing > 0:  # "On(object_1, shelf": the paper's examples drop closing parentheses
        text += ")" * missing
    return text


def _unquoted(args: tuple[str, ...]) -> tuple[str, ...]:
    return tuple(a.strip("'\"") for a in args)


def read_fact(item: str) -> Fact:
    """A fact from "On(cup_1, shelf)", "(on cup_1 shelf)" or "on cup_1 shelf"; the predicate
    name lowercased, the arguments as written."""
    text = _normalised(item, "fact")
    try:
        fact = Fact.parse(text)
    except ValueError:
        raise AnswerError(f"cannot read {item!r} as a fact Name(arg, ...)") from None
    return Fact(fact.predicate, _unquoted(fact.args))


def read_action(item: str) -> GroundAction:
    """An action from "Pick(cup_1, table)", "(pick cup_1 table)" or "pick cup_1 table"; the
    action name lowercased, the arguments as written."""
    text = _normalised(item, "action")
    try:
        action = GroundAction.parse(text)
    except ValueError:
        raise AnswerError(f"cannot read {item!r} as an action Name(arg, ...)") from None
    return GroundAction(action.name, _unquoted(action.args))
