"""A printable summary of a domain (and optionally a problem): what `p2p check-domain` shows."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from p2p_tamp.symbolic.bindings import Bindings, bindings_path_for, load_bindings
from p2p_tamp.symbolic.pddl import load_task, parse_domain


@dataclass(frozen=True)
class DomainSummary:
    """Types (name -> parent), predicates and actions with typed parameters, bindings, problem."""

    domain: str
    types: dict[str, str | None]
    predicates: dict[str, list[str]]
    actions: dict[str, list[str]]
    bindings: dict[str, str] | None  # action -> "primitive(object, target)" when a file exists
    problem: dict[str, Any] | None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _binding_text(bindings: Bindings) -> dict[str, str]:
    out = {}
    for name, b in bindings.actions.items():
        if b.primitive is None:
            out[name] = "pick half of a pick/place pair"
            continue
        params = ", ".join(f"{p.name}∈[{p.low:g}, {p.high:g}] {p.unit}" for p in b.parameters)
        paired = f" (merged with the preceding {b.pairs_with})" if b.pairs_with else ""
        out[name] = f"{b.primitive}{paired}; parameters: {params or 'none'}"
    return out


def summarize(domain_path: Path | str, problem_path: Path | str | None = None) -> DomainSummary:
    """Parse and check a domain, its bindings file if present, and a problem if given."""
    domain = parse_domain(domain_path)
    types = {t.name: (t.father.name if t.father else None) for t in domain.user_types}
    predicates = {
        f.name: [f"{p.name} - {getattr(p.type, 'name', p.type)}" for p in f.signature]
        for f in domain.fluents
    }
    actions = {
        a.name: [f"{p.name} - {getattr(p.type, 'name', p.type)}" for p in a.parameters]
        for a in domain.actions
    }
    bindings_file = bindings_path_for(domain_path)
    bindings = (
        _binding_text(load_bindings(bindings_file, domain)) if bindings_file.exists() else None
    )
    problem = None
    if problem_path is not None:
        task = load_task(domain_path, problem_path)
        problem = {
            "name": task.name,
            "objects": task.objects(),
            "init": sorted(str(f) for f in task.initial_state().facts),
            "goal": sorted(str(f) for f in task.goal().facts),
        }
    return DomainSummary(str(domain.name), types, predicates, actions, bindings, problem)
