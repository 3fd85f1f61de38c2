"""Constrained output for the llm proposer: JSON schemas built from the problem, and the forms
in which endpoints take them.

The goal call's schema is `{"goals": [[fact, ...], ...]}` and the plan call's `{"plans":
[[action, ...], ...]}`, every item an enum of the problem's well-typed ground goal facts or
actions, written as the prompts write them ("On(mug_1, shelf_low)", "Pick(mug_1, table)"). A
constrained decoder can then only write answers that the parser reads, over objects that exist;
whether they make sense (preconditions, the goal) is still judged by the proposer. Enumerating
ground items rather than objects per argument keeps the arity and the types in the grammar too;
a problem with more than MAX_ENUM of them gets plain strings instead (still well-formed JSON).

Endpoints differ in how they are asked (`FORMS`, tried in this order until one is accepted):
OpenAI, vLLM and llama.cpp's own server take `response_format={"type": "json_schema",
"json_schema": {...}}`; llama-cpp-python's server refuses that with HTTP 500 "Input should be
'text' or 'json_object'" and takes `{"type": "json_object", "schema": ...}`; "text" sends none
and reads the free text as before.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Final

#: Request forms, most constrained first.
FORMS: Final = ("json_schema", "json_object", "text")
#: More ground items than this and the schema's items are plain strings (a grammar of that
#: many alternatives costs the server more than the constraint saves).
MAX_ENUM: Final = 2000


@dataclass(frozen=True)
class AnswerSchema:
    """What one call asks for. name: the schema's name ("goals", "plans"), also the answer's one
    key; items: the strings a list may hold (empty: any string); lists: most lists; longest:
    most items in one list."""

    name: str
    items: tuple[str, ...]
    lists: int
    longest: int

    def json_schema(self) -> dict[str, Any]:
        item: dict[str, Any] = {"type": "string"}
        if self.items:
            item = {"type": "string", "enum": list(self.items)}
        inner = {"type": "array", "items": item, "minItems": 1, "maxItems": self.longest}
        outer = {"type": "array", "items": inner, "minItems": 1, "maxItems": self.lists}
        return {
            "type": "object",
            "properties": {self.name: outer},
            "required": [self.name],
            "additionalProperties": False,
        }

    def response_format(self, form: str) -> dict[str, Any] | None:
        """The request's `response_format` in `form` (None for "text")."""
        if form == "json_schema":
            return {
                "type": "json_schema",
                "json_schema": {"name": self.name, "schema": self.json_schema(), "strict": True},
            }
        if form == "json_object":
            return {"type": "json_object", "schema": self.json_schema()}
        if form == "text":
            return None
        raise ValueError(f"unknown output form {form!r}; known: {', '.join(FORMS)}")

    def hint(self) -> str:
        """The line added to a constrained request, so the model knows the shape asked for."""
        return (
            f'- Asked for JSON, I will write one object {{"{self.name}": [[...], ...]}}: the same '
            "list of lists, each item one string as in the examples\n"
        )


def ground_items(
    name: str, signature: Sequence[Sequence[str]], *, capitalise: bool = True
) -> list[str]:
    """Every `Name(a, b)` with argument i from `signature[i]` (objects of the right type), no
    object twice; [] when there would be more than MAX_ENUM."""
    count = 1
    for choices in signature:
        count *= max(1, len(choices))
    if count > MAX_ENUM:
        return []
    label = name[0].upper() + name[1:] if capitalise else name
    return [
        f"{label}({', '.join(args)})"
        for args in itertools.product(*signature)
        if len(set(args)) == len(args)
    ]


def bounded(items: Sequence[str]) -> tuple[str, ...]:
    """`items` as a schema's enum, or () (any string) past MAX_ENUM."""
    return tuple(items) if len(items) <= MAX_ENUM else ()
