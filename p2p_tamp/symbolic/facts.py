"""Relations → PDDL facts, defined once by predicate name, for ground truth and for the model.

The domain's facts are logical combinations of the decoded (or true) relations of the paper's
appendix:

* ``(on a b)``       = above(a, b) ∧ contact(a, b), a movable
* ``(inside a b)``   = inside(a, b), a movable
* ``(blocking a b)`` = blocking_behind(a, b) ∨ blocking_inside(a, b) — a blocks b
* ``(opened d)``     = drawer_open(d), ``(closed d)`` = ¬drawer_open(d), d a drawer

Ground truth passes 0/1 relations (any threshold in (0, 1) then decides the same); the model
passes probabilities and the thresholds calibrated beside its checkpoint. The probability of a
fact is the product of its conjuncts, 1 − ∏(1 − p) of its disjuncts, and 1 − p of a negation, so
the optimiser scores goals with the same definitions (`fact_probability` works on numpy arrays
and on torch tensors alike).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, fields
from typing import Any, Final, Literal

import numpy as np

from p2p_tamp.symbolic.records import Fact
from p2p_tamp.vocabulary import FEASIBILITY_PREDICATES, SPATIAL_PREDICATES, UNARY_PREDICATES

Mode = Literal["all", "any", "not"]


@dataclass(frozen=True)
class FactDefinition:
    """A fact predicate as relations over the same arguments: all / any of them, or not the one."""

    predicate: str
    mode: Mode
    relations: tuple[str, ...]
    arity: int


FACT_DEFINITIONS: Final[dict[str, FactDefinition]] = {
    d.predicate: d
    for d in (
        FactDefinition("on", "all", ("above", "contact"), 2),
        FactDefinition("inside", "all", ("inside",), 2),
        FactDefinition("blocking", "any", ("blocking_behind", "blocking_inside"), 2),
        FactDefinition("opened", "all", ("drawer_open",), 1),
        FactDefinition("closed", "not", ("drawer_open",), 1),
    )
}

#: The predicates perception gives (the model's facts, and `hidden` for what no cloud shows);
#: every other predicate of a domain (hand-empty, container, a user's bookkeeping such as
#: "put away") is tracked symbolically: the :init's value, then the plan's effects.
PERCEIVED_PREDICATES: Final = frozenset({*FACT_DEFINITIONS, "hidden"})


def tracked_facts(facts: Iterable[Fact]) -> frozenset[Fact]:
    """The facts of `facts` that are tracked symbolically, not perceived."""
    return frozenset(f for f in facts if f.predicate not in PERCEIVED_PREDICATES)


#: The relations the facts are made of, i.e. the thresholds a detector needs.
FACT_RELATIONS: Final = (
    "above",
    "contact",
    "inside",
    "blocking_behind",
    "blocking_inside",
    "drawer_open",
)


@dataclass(frozen=True)
class FactThresholds:
    """Decision threshold per relation: the relation holds when its probability exceeds it."""

    above: float
    contact: float
    inside: float
    blocking_behind: float
    blocking_inside: float
    drawer_open: float

    @classmethod
    def exact(cls) -> FactThresholds:
        """For 0/1 ground-truth relations."""
        return cls(**dict.fromkeys(FACT_RELATIONS, 0.5))

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any], source: str = "thresholds") -> FactThresholds:
        """From a checkpoint's `thresholds` table; a missing or non-numeric entry is an error
        naming the key (never a silent default)."""
        values: dict[str, float] = {}
        for field in fields(cls):
            value = mapping.get(field.name)
            if not isinstance(value, int | float) or not 0.0 < float(value) < 1.0:
                raise ValueError(
                    f"{source}: {field.name!r} must be a probability threshold in (0, 1), "
                    f"got {value!r}"
                )
            values[field.name] = float(value)
        return cls(**values)

    def of(self, relation: str) -> float:
        value: float = getattr(self, relation)
        return value


@dataclass(frozen=True, eq=False)
class RelationArrays:
    """Relations of M named objects as arrays (probabilities or 0/1), in vocabulary order.

    unary (M, 3), spatial (M, M, 9), feasibility (M, M, 2); binary entries [a, b] read pred(a, b).
    """

    names: tuple[str, ...]
    unary: np.ndarray
    spatial: np.ndarray
    feasibility: np.ndarray

    def relation(self, name: str) -> np.ndarray:
        """(M,) for a unary relation, (M, M) for a binary one."""
        if name in UNARY_PREDICATES:
            return np.asarray(self.unary[:, UNARY_PREDICATES.index(name)])
        if name in SPATIAL_PREDICATES:
            return np.asarray(self.spatial[..., SPATIAL_PREDICATES.index(name)])
        if name in FEASIBILITY_PREDICATES:
            return np.asarray(self.feasibility[..., FEASIBILITY_PREDICATES.index(name)])
        known = (*UNARY_PREDICATES, *SPATIAL_PREDICATES, *FEASIBILITY_PREDICATES)
        raise ValueError(f"unknown relation {name!r}; known: {', '.join(known)}")


@dataclass(frozen=True, order=True)
class ScoredFact:
    """A fact with the probability the relations give it (1.0 / 0.0 for ground truth)."""

    fact: Fact
    probability: float


def fact_probability(definition: FactDefinition, parts: list[Any]) -> Any:
    """Combine the relation probabilities `parts` (arrays or tensors, one per relation)."""
    if definition.mode == "all":
        out = parts[0]
        for part in parts[1:]:
            out = out * part
        return out
    if definition.mode == "any":
        miss = 1 - parts[0]
        for part in parts[1:]:
            miss = miss * (1 - part)
        return 1 - miss
    return 1 - parts[0]


def fact_value(predicate: str, relation: Callable[[str], Any]) -> Any:
    """The probability of a fact from `relation(name)`, each relation's probability on the
    fact's arguments (an array, tensor or float): the one formula of the module docstring."""
    definition = FACT_DEFINITIONS[predicate]
    return fact_probability(definition, [relation(r) for r in definition.relations])


def _holds(
    definition: FactDefinition, parts: list[np.ndarray], thresholds: FactThresholds
) -> np.ndarray:
    decided = [p > thresholds.of(r) for p, r in zip(parts, definition.relations, strict=True)]
    if definition.mode == "all":
        return np.logical_and.reduce(decided)
    if definition.mode == "any":
        return np.logical_or.reduce(decided)
    return ~decided[0]


def facts_from_relations(
    relations: RelationArrays,
    thresholds: FactThresholds,
    movable: np.ndarray,
    drawers: np.ndarray,
) -> tuple[ScoredFact, ...]:
    """The facts that hold, sorted, with their probabilities.

    movable, drawers: (M,) bool, which objects can be the first argument of on/inside/blocking and
    which are drawers (opened/closed). Blocking is only between distinct movable objects.
    """
    names = relations.names
    m = len(names)
    off_diagonal = ~np.eye(m, dtype=bool)
    out: list[ScoredFact] = []
    for definition in FACT_DEFINITIONS.values():
        parts = [relations.relation(r) for r in definition.relations]
        holds = _holds(definition, parts, thresholds)
        probability = fact_probability(definition, parts)
        if definition.arity == 1:
            for i in np.flatnonzero(holds & drawers):
                out.append(
                    ScoredFact(Fact(definition.predicate, (names[i],)), float(probability[i]))
                )
            continue
        allowed = movable[:, None] & off_diagonal
        if definition.predicate == "blocking":
            allowed &= movable[None, :]
        for a, b in zip(*np.nonzero(holds & allowed), strict=True):
            fact = Fact(definition.predicate, (names[a], names[b]))
            out.append(ScoredFact(fact, float(probability[a, b])))
    return tuple(sorted(out))


def relation_lookup(names: tuple[str, ...]) -> Callable[[Fact], tuple[int, ...]]:
    """Fact → argument indices into `names`; ValueError naming an unknown predicate or object."""

    def indices(fact: Fact) -> tuple[int, ...]:
        definition = FACT_DEFINITIONS.get(fact.predicate)
        if definition is None:
            raise ValueError(
                f"{fact}: the model cannot score {fact.predicate!r}; it scores "
                f"{', '.join(FACT_DEFINITIONS)}"
            )
        if len(fact.args) != definition.arity:
            raise ValueError(f"{fact}: {fact.predicate} takes {definition.arity} arguments")
        missing = [a for a in fact.args if a not in names]
        if missing:
            raise ValueError(
                f"{fact}: {', '.join(missing)} is not an observed object; observed: "
                f"{', '.join(names)}"
            )
        return tuple(names.index(a) for a in fact.args)

    return indices
