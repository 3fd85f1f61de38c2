"""Bindings: how each PDDL action maps to a manipulation primitive, read from a TOML file.

A domain is PDDL plus `<domain>.bindings.toml` next to it; no Python is needed for a new domain.
Consecutive Pick(a, b) + Place(a, c) actions become one pick_and_place(a, c) primitive step, as in
the paper's appendix ("Connections between RD models and LLMs").
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import unified_planning.model as up_model

from p2p_tamp.symbolic.records import GroundAction, Skeleton
from p2p_tamp.vocabulary import PRIMITIVE_PARAMETERS, PRIMITIVES

PICK_ROLE = "pick"
_FRAMES = ("world", "target", "object")


class BindingsError(ValueError):
    """A bad bindings file; `str()` is one line naming the file, line where known, and the key."""

    def __init__(self, path: Path, message: str, line: int | None = None) -> None:
        self.path = path
        self.line = line
        self.reason = message
        where = f"{path}:{line}" if line is not None else str(path)
        super().__init__(f"{where}: {message}")

    def __reduce__(self) -> tuple[type[BindingsError], tuple[Path, str, int | None]]:
        # Raised in sweep / evaluate workers: the default pickling passes only str(self) back.
        return type(self), (self.path, self.reason, self.line)


@dataclass(frozen=True)
class ParameterSpec:
    """One continuous parameter of a primitive: name, bounds [low, high], unit and frame."""

    name: str
    low: float
    high: float
    unit: str
    frame: str


@dataclass(frozen=True)
class ActionBinding:
    """How one PDDL action maps to a primitive. `primitive` is None for the pick half of a pair."""

    action: str
    primitive: str | None
    object_arg: int
    target_arg: int | None
    pairs_with: str | None
    parameters: tuple[ParameterSpec, ...]


@dataclass(frozen=True)
class PrimitiveStep:
    """One primitive of a plan: which skill, on which object, towards which target surface."""

    primitive: str
    object: str
    target: str | None
    parameters: tuple[ParameterSpec, ...]
    actions: tuple[GroundAction, ...]  # the PDDL action(s) this step came from

    def __str__(self) -> str:
        args = ", ".join(a for a in (self.object, self.target) if a is not None)
        return f"{self.primitive}({args})"


@dataclass(frozen=True)
class Bindings:
    """All action bindings of a domain, by action name."""

    path: Path
    actions: Mapping[str, ActionBinding]

    def to_primitives(self, skeleton: Skeleton) -> tuple[PrimitiveStep, ...]:
        """Turn a PDDL skeleton into primitive steps, merging pick + place/toss pairs.

        Raises ValueError for an unbound action or a pick that is not followed by its pair.
        """
        steps: list[PrimitiveStep] = []
        pending: GroundAction | None = None
        for action in skeleton.actions:
            binding = self.actions.get(action.name)
            if binding is None:
                raise ValueError(f"action {action.name!r} has no binding in {self.path}")
            obj = action.args[binding.object_arg]
            if binding.primitive is None:
                if pending is not None:
                    raise ValueError(f"{pending} is followed by {action}, not by its place/toss")
                pending = action
                continue
            sources: tuple[GroundAction, ...] = (action,)
            if binding.pairs_with is not None:
                pick_binding = self.actions[binding.pairs_with]
                if pending is None or pending.name != binding.pairs_with:
                    raise ValueError(f"{action} is not preceded by {binding.pairs_with}({obj}, …)")
                if pending.args[pick_binding.object_arg] != obj:
                    raise ValueError(f"{pending} is followed by {action} of another object")
                sources = (pending, action)
                pending = None
            elif pending is not None:
                raise ValueError(f"{pending} is followed by {action}, not by its place/toss")
            target = action.args[binding.target_arg] if binding.target_arg is not None else None
            steps.append(PrimitiveStep(binding.primitive, obj, target, binding.parameters, sources))
        if pending is not None:
            raise ValueError(f"{pending} ends the plan without a place/toss")
        return tuple(steps)


def bindings_path_for(domain_path: Path | str) -> Path:
    """`domains/kitchen.pddl` -> `domains/kitchen.bindings.toml`."""
    path = Path(domain_path)
    return path.with_name(path.stem + ".bindings.toml")


def _line_of(text: str, pattern: str) -> int | None:
    regex = re.compile(pattern)
    for number, line in enumerate(text.splitlines(), start=1):
        if regex.search(line):
            return number
    return None


def load_bindings(path: Path | str, domain: up_model.Problem) -> Bindings:
    """Read and check a bindings file against the domain it binds; BindingsError on any fault."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise BindingsError(path, "file not found") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        match = re.search(r"line (\d+)", str(error))
        line = int(match.group(1)) if match else None
        raise BindingsError(path, f"TOML syntax error: {error}", line) from None

    lines = text.splitlines()

    def fail(action: str, key: str, message: str) -> BindingsError:
        # The key's line inside the action's own table (the header if the key is not there).
        header = _line_of(text, rf"^\s*\[actions\.{re.escape(action)}\]")
        line = header
        if key and header is not None:
            first, last = key.split(".")[0], key.split(".")[-1]
            for number in range(header + 1, len(lines) + 1):
                content = lines[number - 1]
                if content.lstrip().startswith("["):
                    break
                if re.match(rf"^\s*{re.escape(first)}\s*[=.]", content) and last in content:
                    line = number
                    break
        return BindingsError(path, f"actions.{action}{'.' + key if key else ''}: {message}", line)

    actions_table = data.get("actions")
    if not isinstance(actions_table, dict) or not actions_table:
        raise BindingsError(path, "missing [actions.<name>] tables")
    known_actions = {a.name: a for a in domain.actions}
    bindings: dict[str, ActionBinding] = {}
    for name, entry in actions_table.items():
        if name not in known_actions:
            raise fail(
                name, "", f"unknown action; the domain has {', '.join(sorted(known_actions))}"
            )
        if not isinstance(entry, dict):
            raise fail(name, "", "must be a table")
        bindings[name] = _parse_binding(name, entry, known_actions[name], fail)
    for name, binding in bindings.items():
        if binding.pairs_with is not None:
            partner = bindings.get(binding.pairs_with)
            if partner is None or partner.primitive is not None:
                raise fail(
                    name,
                    "pairs_with",
                    f"{binding.pairs_with!r} is not an action with role = 'pick'",
                )
    unbound = sorted(set(known_actions) - set(bindings))
    if unbound:
        raise BindingsError(path, f"actions without a binding: {', '.join(unbound)}")
    return Bindings(path, bindings)


def _parse_binding(
    name: str, entry: dict[str, Any], action: up_model.Action, fail: Any
) -> ActionBinding:
    allowed = {"primitive", "role", "object", "target", "pairs_with", "parameters"}
    for key in entry:
        if key not in allowed:
            raise fail(name, key, f"unknown key; allowed: {', '.join(sorted(allowed))}")
    params = [p.name for p in action.parameters]

    def arg_index(key: str) -> int | None:
        value = entry.get(key)
        if value is None:
            return None
        if value not in params:
            raise fail(name, key, f"{value!r} is not an argument of {name} ({', '.join(params)})")
        return params.index(value)

    object_arg = arg_index("object")
    if object_arg is None:
        raise fail(name, "object", "missing: which argument is the manipulated object")
    target_arg = arg_index("target")
    role = entry.get("role")
    primitive = entry.get("primitive")
    if role is not None:
        if role != PICK_ROLE or primitive is not None:
            raise fail(
                name, "role", f"only role = '{PICK_ROLE}' (without a primitive) is supported"
            )
        return ActionBinding(name, None, object_arg, target_arg, None, ())
    if primitive not in PRIMITIVES:
        raise fail(name, "primitive", f"{primitive!r} is not one of {', '.join(PRIMITIVES)}")
    pairs_with = entry.get("pairs_with")
    raw = entry.get("parameters", {})
    expected = PRIMITIVE_PARAMETERS[primitive]
    if not isinstance(raw, dict) or tuple(raw) != expected:
        got = ", ".join(raw) if isinstance(raw, dict) else repr(raw)
        raise fail(
            name, "parameters", f"{primitive} takes parameters ({', '.join(expected)}), got ({got})"
        )
    specs = []
    for pname, spec in raw.items():
        key = f"parameters.{pname}"
        if not isinstance(spec, dict):
            raise fail(name, key, "must be a table {low, high, unit, frame}")
        low, high = spec.get("low"), spec.get("high")
        if not all(isinstance(v, int | float) and math.isfinite(v) for v in (low, high)):
            raise fail(name, key, f"low and high must be finite numbers, got {low!r}, {high!r}")
        assert isinstance(low, int | float) and isinstance(high, int | float)
        if not low < high:
            raise fail(name, key, f"low ({low}) must be below high ({high})")
        frame = spec.get("frame", "world")
        if frame not in _FRAMES:
            raise fail(name, key, f"frame {frame!r} is not one of {', '.join(_FRAMES)}")
        specs.append(
            ParameterSpec(pname, float(low), float(high), str(spec.get("unit", "m")), frame)
        )
    return ActionBinding(name, primitive, object_arg, target_arg, pairs_with, tuple(specs))
