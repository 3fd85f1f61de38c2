"""The closed vocabulary shared by every stage: predicates, primitives and tensor sizes.

Sim computes ground-truth predicates in this order, data stores them in this order, and the model's
decoders emit them in this order, so an index means the same thing everywhere.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

#: Points per object cloud after farthest-point sampling (paper appendix, "Encoder").
POINTS_PER_OBJECT: Final = 128
#: Most objects (movable objects plus environment segments) in one scene; the slot embedding size.
MAX_OBJECTS: Final = 8

#: Unary predicates, decoded per object: (M, 3). "movable" is 0 for environment parts (shelves).
UNARY_PREDICATES: Final = ("movable", "is_drawer", "drawer_open")
#: Spatial binary predicates, decoded per ordered pair (a, b): (M, M, 9). Read as pred(a, b).
SPATIAL_PREDICATES: Final = (
    "left",
    "right",
    "front",
    "behind",
    "above",
    "below",
    "contact",
    "boundary",
    "inside",
)
#: Feasibility binary predicates, decoded per ordered pair (a, b): (M, M, 2).
FEASIBILITY_PREDICATES: Final = ("blocking_behind", "blocking_inside")
#: Every decoded predicate, unary then spatial then feasibility.
PREDICATES: Final = (*UNARY_PREDICATES, *SPATIAL_PREDICATES, *FEASIBILITY_PREDICATES)

#: Manipulation primitives (skills). Each has its own dynamics transformer and action encoder.
PRIMITIVES: Final = ("pick_and_place", "pick_and_toss", "open", "close")
#: Continuous parameters per primitive, in order; all in metres, world frame.
PRIMITIVE_PARAMETERS: Final[dict[str, tuple[str, ...]]] = {
    "pick_and_place": ("x", "y"),
    "pick_and_toss": ("x", "y"),
    "open": ("displacement",),
    "close": ("displacement",),
}
#: Width of the padded continuous-parameter vector stored with every action.
MAX_PARAMETERS: Final = max(len(p) for p in PRIMITIVE_PARAMETERS.values())
#: A placement "interpenetrates" when two bodies overlap by more than this (m) right after its
#: teleport: what execution judges (`sim.execution`) and the interpenetration decoder learns.
PENETRATION_TOLERANCE: Final = 0.005


def primitive_index(name: str) -> int:
    """Index of a primitive in PRIMITIVES; a clear error for an unknown name."""
    try:
        return PRIMITIVES.index(name)
    except ValueError:
        raise ValueError(f"unknown primitive {name!r}; known: {', '.join(PRIMITIVES)}") from None


@dataclass(frozen=True)
class PlanStep:
    """One primitive with its arguments, from the plan to the executor: `object` is moved (or the
    drawer opened / closed), `target` the surface or bin (None, or the drawer itself, for open /
    close), `params` as PRIMITIVE_PARAMETERS says (world frame, metres)."""

    primitive: str
    object: str
    target: str | None
    params: tuple[float, ...]

    def __str__(self) -> str:
        values = ", ".join(f"{v:+.3f}" for v in self.params)
        args = ", ".join(a for a in (self.object, self.target) if a)
        return f"{self.primitive}({args}; {values})"
