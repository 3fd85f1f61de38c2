"""Ground-truth predicates from world-frame bounding boxes and a contact matrix (vectorised).

Conventions: world frame, metres, z up; the robot and default camera look along +y, so
``front`` is the −y side and ``behind`` the +y side; ``left`` is −x and ``right`` is +x.
Every binary predicate ``pred[a, b]`` reads pred(a, b): "a is <pred> b".

Definitions follow the paper appendix ("Predicates Definition") and the authors' release
(reference/official-code-facts.md):

* left/right, front/behind, below/above on x, y, z: a's centre lies beyond b's box on that axis and
  a's near face does not pass b's centre (``c_a ≥ max_b`` and ``min_a ≥ c_b`` for the + side,
  mirrored for the − side), and a lies within a cone of half-angle :data:`CONE_HALF_ANGLE_DEG`
  around that axis in both planes containing it. Deliberate difference from the release: the
  cone's lateral offset is measured from b's box, not b's centre (zero when a's centre is over b's
  footprint), so an object near the edge of a wide shelf is still above it; for small objects the
  two tests agree to within the objects' half-widths.
* contact: true geometry, signed distance ≤ :data:`CONTACT_DISTANCE` (python-fcl), computed by the
  world and passed in here.
* boundary: above(a, b), b larger than :data:`BOUNDARY_MIN_SIZE` in x and y, and a's xy centre
  within :data:`BOUNDARY_EDGE_DISTANCE` of an edge of b's footprint.
* inside: a's box strictly within b's in x and y; in z, ``min_a < max_b − 0.03``,
  ``min_a > min_b − 0.03`` and ``max_a < max_b + 0.14`` (:data:`INSIDE_*`).
* blocking_behind(a, b): behind(b, a) and both a and b are in the constrained space, i.e.
  above(·, shelf_low) and below(·, shelf_high). blocking_inside(a, b): inside(b, a) and both in the
  constrained space. Both only between distinct movable objects; all false without a cupboard.
* unary: movable (1 for objects, 0 for environment parts), is_drawer, drawer_open (joint opening
  greater than :data:`DRAWER_OPEN_THRESHOLD`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final

import numpy as np

from p2p_tamp.symbolic.facts import FactThresholds, RelationArrays, facts_from_relations
from p2p_tamp.symbolic.records import Fact
from p2p_tamp.vocabulary import FEASIBILITY_PREDICATES, SPATIAL_PREDICATES, UNARY_PREDICATES

#: Half-angle of the direction cone of left/right/front/behind/above/below (release: ≈ 80°).
CONE_HALF_ANGLE_DEG: Final = 80.0
#: Largest signed distance (m) counted as contact: covers PyBullet's resting gap and margin.
CONTACT_DISTANCE: Final = 0.005
#: boundary: the supporting object must be larger than this in x and y (m).
BOUNDARY_MIN_SIZE: Final = 0.2
#: boundary: the upper object's xy centre is within this distance of the support's edge (m).
BOUNDARY_EDGE_DISTANCE: Final = 0.10
#: inside: z margins (m) of the official test, see the module docstring.
INSIDE_BOTTOM_BELOW_TOP: Final = 0.03
INSIDE_BOTTOM_ABOVE_BOTTOM: Final = 0.03
INSIDE_TOP_ABOVE_TOP: Final = 0.14
#: drawer_open: joint position (m) beyond which a drawer counts as open.
DRAWER_OPEN_THRESHOLD: Final = 0.03

_IDX = {name: i for i, name in enumerate(SPATIAL_PREDICATES)}
_FEASIBILITY_IDX = {name: i for i, name in enumerate(FEASIBILITY_PREDICATES)}


@dataclass(frozen=True, eq=False)
class TrueRelations:
    """Ground truth for the M named segments, in ``names`` order (objects first, then shelves…).

    unary: (M, 3) bool in UNARY_PREDICATES order; spatial: (M, M, 9) bool in SPATIAL_PREDICATES
    order, ``spatial[a, b, k]`` = pred_k(a, b); feasibility: (M, M, 2) bool in
    FEASIBILITY_PREDICATES order. Read a predicate by name with :meth:`relation`.
    """

    names: tuple[str, ...]
    unary: np.ndarray
    spatial: np.ndarray
    feasibility: np.ndarray

    def spatial_of(self, predicate: str, a: str, b: str) -> bool:
        """Value of spatial ``predicate``(a, b)."""
        k = SPATIAL_PREDICATES.index(predicate)
        return bool(self.spatial[self.names.index(a), self.names.index(b), k])

    def feasibility_of(self, predicate: str, a: str, b: str) -> bool:
        """Value of feasibility ``predicate``(a, b)."""
        k = FEASIBILITY_PREDICATES.index(predicate)
        return bool(self.feasibility[self.names.index(a), self.names.index(b), k])

    def unary_of(self, predicate: str, a: str) -> bool:
        """Value of unary ``predicate``(a)."""
        return bool(self.unary[self.names.index(a), UNARY_PREDICATES.index(predicate)])

    def relation(self, predicate: str) -> np.ndarray:
        """(M,) bool for a unary ``predicate``, (M, M) bool for a binary one ([a, b] = pred(a, b))."""
        return self.arrays().relation(predicate)

    def arrays(self) -> RelationArrays:
        """The same relations as the record :func:`~p2p_tamp.symbolic.facts.facts_from_relations`
        reads (the model's decoded relations take the same form)."""
        return RelationArrays(self.names, self.unary, self.spatial, self.feasibility)

    def subset(self, names: tuple[str, ...]) -> TrueRelations:
        """The relations restricted to ``names`` (in that order)."""
        idx = np.array([self.names.index(n) for n in names], dtype=np.int64)
        return TrueRelations(
            names,
            self.unary[idx],
            self.spatial[np.ix_(idx, idx)],
            self.feasibility[np.ix_(idx, idx)],
        )


def directional(lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """left, right, front, behind, below, above as (N, N, 6) bool from AABBs (N, 3) each.

    Order of the last axis: (−x, +x, −y, +y, −z, +z) = (left, right, front, behind, below, above).
    """
    centre = (lower + upper) / 2
    ca = centre[:, None, :]  # a along rows
    cb = centre[None, :, :]
    lo_a, hi_a = lower[:, None, :], upper[:, None, :]
    lo_b, hi_b = lower[None, :, :], upper[None, :, :]
    neg = (ca <= lo_b) & (hi_a <= cb)
    pos = (ca >= hi_b) & (lo_a >= cb)
    # Lateral offset of a's centre from b's box; axial offset between centres.
    lateral = np.maximum(np.maximum(lo_b - ca, ca - hi_b), 0.0)
    axial = np.abs(ca - cb)
    tan_cone = math.tan(math.radians(CONE_HALF_ANGLE_DEG))
    out = np.zeros((*neg.shape[:2], 6), dtype=bool)
    for k in range(3):
        others = [j for j in range(3) if j != k]
        cone = np.all(lateral[..., others] <= tan_cone * axial[..., k : k + 1], axis=-1)
        out[..., 2 * k] = neg[..., k] & cone
        out[..., 2 * k + 1] = pos[..., k] & cone
    return out


def inside(lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """inside(a, b) as (N, N) bool from AABBs (N, 3): a within b in xy, z margins as documented."""
    lo_a, hi_a = lower[:, None, :], upper[:, None, :]
    lo_b, hi_b = lower[None, :, :], upper[None, :, :]
    xy = np.all((lo_a[..., :2] > lo_b[..., :2]) & (hi_a[..., :2] < hi_b[..., :2]), axis=-1)
    z = (
        (lo_a[..., 2] < hi_b[..., 2] - INSIDE_BOTTOM_BELOW_TOP)
        & (lo_a[..., 2] > lo_b[..., 2] - INSIDE_BOTTOM_ABOVE_BOTTOM)
        & (hi_a[..., 2] < hi_b[..., 2] + INSIDE_TOP_ABOVE_TOP)
    )
    out = xy & z
    np.fill_diagonal(out, False)
    return out


def boundary(lower: np.ndarray, upper: np.ndarray, above: np.ndarray) -> np.ndarray:
    """boundary(a, b) as (N, N) bool: above(a, b), b large, a's xy centre near b's edge."""
    centre = (lower[:, :2] + upper[:, :2]) / 2
    ca = centre[:, None, :]
    lo_b, hi_b = lower[None, :, :2], upper[None, :, :2]
    large = np.all(upper[:, :2] - lower[:, :2] > BOUNDARY_MIN_SIZE, axis=-1)[None, :]
    within = np.all((ca >= lo_b) & (ca <= hi_b), axis=-1)
    to_edge_inside = np.minimum(ca - lo_b, hi_b - ca).min(axis=-1)
    outside_gap = np.linalg.norm(np.maximum(np.maximum(lo_b - ca, ca - hi_b), 0.0), axis=-1)
    near = np.where(within, to_edge_inside, outside_gap) <= BOUNDARY_EDGE_DISTANCE
    return above & large & near


def compute_relations(
    names: tuple[str, ...],
    lower: np.ndarray,
    upper: np.ndarray,
    contact: np.ndarray,
    movable: np.ndarray,
    is_drawer: np.ndarray,
    drawer_opening: np.ndarray,
    shelf_low: int | None,
    shelf_high: int | None,
) -> TrueRelations:
    """All predicates for N parts.

    lower, upper: (N, 3) world AABB corners; contact: (N, N) bool symmetric; movable, is_drawer:
    (N,) bool; drawer_opening: (N,) joint positions (m, 0 for non-drawers); shelf_low/shelf_high:
    indices of the two cupboard layers (None without a cupboard).
    """
    n = len(names)
    d = directional(lower, upper)
    spatial = np.zeros((n, n, len(SPATIAL_PREDICATES)), dtype=bool)
    for k, key in enumerate(("left", "right", "front", "behind", "below", "above")):
        spatial[..., _IDX[key]] = d[..., k]
    contact = contact.copy()
    np.fill_diagonal(contact, False)
    spatial[..., _IDX["contact"]] = contact
    spatial[..., _IDX["boundary"]] = boundary(lower, upper, spatial[..., _IDX["above"]])
    spatial[..., _IDX["inside"]] = inside(lower, upper)

    by_name = {
        "movable": movable,
        "is_drawer": is_drawer,
        "drawer_open": is_drawer & (drawer_opening > DRAWER_OPEN_THRESHOLD),
    }
    unary = np.stack([by_name[name] for name in UNARY_PREDICATES], axis=-1)
    feasibility = np.zeros((n, n, len(FEASIBILITY_PREDICATES)), dtype=bool)
    if shelf_low is not None and shelf_high is not None:
        constrained = (
            spatial[:, shelf_low, _IDX["above"]] & spatial[:, shelf_high, _IDX["below"]] & movable
        )
        both = constrained[:, None] & constrained[None, :]
        np.fill_diagonal(both, False)
        # blocking_behind(a, b) needs behind(b, a), blocking_inside(a, b) needs inside(b, a):
        # transpose so rows index a.
        behind, within = spatial[..., _IDX["behind"]], spatial[..., _IDX["inside"]]
        feasibility[..., _FEASIBILITY_IDX["blocking_behind"]] = behind.T & both
        feasibility[..., _FEASIBILITY_IDX["blocking_inside"]] = within.T & both
    return TrueRelations(names, unary.astype(bool), spatial, feasibility)


def pddl_facts(relations: TrueRelations) -> tuple[Fact, ...]:
    """PDDL facts implied by ``relations``, sorted, as
    :func:`~p2p_tamp.symbolic.facts.facts_from_relations` defines them for the model too.

    ``(on a b)``: a movable, above(a, b) and contact(a, b). ``(inside a b)``: a movable and
    inside(a, b). ``(blocking a b)``: a blocks b — b cannot be picked until a moves — i.e.
    blocking_behind(a, b) or blocking_inside(a, b). ``(opened d)`` / ``(closed d)`` for drawers.
    """
    scored = facts_from_relations(
        relations.arrays(),
        FactThresholds.exact(),
        relations.relation("movable"),
        relations.relation("is_drawer"),
    )
    return tuple(s.fact for s in scored)
