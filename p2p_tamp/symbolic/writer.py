"""Write PDDL problem files from objects, facts and goals (used for catalogues and scene problems)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from p2p_tamp.symbolic.records import Fact, Goal


def problem_pddl(
    name: str,
    domain: str,
    objects: Mapping[str, str],
    init: Iterable[Fact],
    goal: Goal,
    comment: str = "",
) -> str:
    """A PDDL problem: `objects` maps object name -> type; facts are written sorted, one per line."""
    by_type: dict[str, list[str]] = {}
    for obj, type_name in objects.items():
        by_type.setdefault(type_name, []).append(obj)
    lines = [f"; {line}" for line in comment.splitlines()]
    lines.append(f"(define (problem {name})")
    lines.append(f"  (:domain {domain})")
    lines.append("  (:objects")
    lines.extend(f"    {' '.join(names)} - {type_name}" for type_name, names in by_type.items())
    lines.append("  )")
    lines.append("  (:init")
    lines.extend(f"    {fact.pddl()}" for fact in sorted(set(init)))
    lines.append("  )")
    lines.append("  (:goal (and")
    lines.extend(f"    {fact.pddl()}" for fact in sorted(goal.facts))
    lines.append("  ))")
    lines.append(")")
    return "\n".join(lines) + "\n"
