"""What the optimiser optimises: a skeleton's primitive steps with world-frame parameter bounds,
over one detected scene, towards a goal.

Bounds come from the bindings: a `target`-frame offset is relative to the centre of the target's
*free region*, the part of its footprint (a shelf's from the map, else its cloud's) that no
other observed surface covers (the table in front of the cupboard, not under it), clipped to that
region shrunk by the moved object's half-footprint. Targets that are not observed segments (the
bin) take their centre from the scene's static environment, which the robot knows as a map.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Final

import numpy as np
import torch
from torch import Tensor

from p2p_tamp.detect.detector import Detection
from p2p_tamp.model.extent import TRIM, ExtentDecoder, snap_to_cloud
from p2p_tamp.model.interpenetration import InterpenetrationDecoder
from p2p_tamp.model.scaling import ScoreScaling
from p2p_tamp.symbolic.bindings import PrimitiveStep
from p2p_tamp.symbolic.facts import FactThresholds
from p2p_tamp.symbolic.records import Fact
from p2p_tamp.translate import world_bounds
from p2p_tamp.vocabulary import MAX_PARAMETERS

#: Kept between a placed object's footprint and its region's edge (m).
EDGE_MARGIN = 0.005
#: Depth (m) of the strip in front of the furniture that counts as the table's free region.
FRONT_STRIP = 0.4


@dataclass(frozen=True)
class Region:
    """An axis-aligned placement region: xy corners (world, m) and the surface's top z."""

    low: np.ndarray  # (2,)
    high: np.ndarray  # (2,)
    top: float


@dataclass(frozen=True)
class StepSpec:
    """One primitive step to parameterise: names, world-frame bounds (MAX_PARAMETERS,) of which
    the first `dims` are used, and the target's free region (None for open/close, the bin)."""

    primitive: str
    obj: str
    target: str | None
    low: np.ndarray
    high: np.ndarray
    dims: int
    region: Region | None

    def __str__(self) -> str:
        return f"{self.primitive}({', '.join(a for a in (self.obj, self.target) if a)})"


#: Gap required between two predicted cloud boxes in xy (m), by default: partial-view clouds are
#: smaller than the objects by a few millimetres, and execution tolerates 5 mm of
#: interpenetration.
CLEARANCE: Final = 0.004
#: Where the optimiser's object extents come from: "cloud", each cloud's own box and
#: minimum-area rectangle; "learned", the movable objects' from the checkpoint's extent decoder
#: (`model.extent`: the object's box read from its encoded cloud, for masks as a segmenter
#: gives them) and the surfaces' tops from the map (`learned_extents`); "crop", as "learned",
#: and each movable object's cloud is cut to the decoder's box, or stretched to fill it, before
#: the model reads it (`detect.state.crop_to_extents`), and each support surface's cut to its
#: map box (`crop_to_map`): the default.
EXTENTS: Final = ("cloud", "learned", "crop")
#: Angle step (degrees) of the footprint rectangles' orientation search.
FOOTPRINT_STEP: Final = 5.0
#: How placements' collisions are judged: "geometric", the predicted footprints' gap against
#: the clearance; "learned", the paper's checker (Eq. 2): the checkpoint's interpenetration
#: decoder (`model.interpenetration`) between the placed object and every other movable
#: object, read from the rollout's latents after the step, against its calibrated threshold;
#: "both", either rejects.
CHECKERS: Final = ("geometric", "learned", "both")


@dataclass(frozen=True, eq=False)
class Extents:
    """Every object's extent as the optimiser judges it, at the observation, world frame, m:
    low, high (M, 3) box corners (absent objects +inf / −inf); centre (M, 2), axes (M, 2, 2)
    (columns, unit) and half (M, 2): its xy footprint rectangle; anchor (M, 2): the point a
    placement's (x, y) puts there (the robot moves an object's centre to it), estimated as the
    box's centre. A rollout moves them by the predicted displacements."""

    low: Tensor
    high: Tensor
    centre: Tensor
    axes: Tensor
    half: Tensor
    anchor: Tensor


def footprints(xy: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """Minimum-area rectangles around clouds `xy` (M, P, 2): centres (M, 2), axes (M, 2, 2)
    (columns, unit) and half-extents (M, 2). The rectangle's orientation is searched every
    FOOTPRINT_STEP degrees over a quarter turn (a partial cloud's principal axes are not its
    object's: two visible faces of a box form an L)."""
    mean = xy.mean(1, keepdim=True)
    centred = xy - mean  # (M, P, 2)
    angles = torch.deg2rad(torch.arange(0.0, 90.0, FOOTPRINT_STEP, dtype=xy.dtype))  # (A,)
    cos, sin = torch.cos(angles), torch.sin(angles)
    axes = torch.stack([torch.stack([cos, sin], -1), torch.stack([-sin, cos], -1)], -1)  # (A, 2, 2)
    along = torch.einsum("mpi,aij->mapj", centred, axes)  # (M, A, P, 2)
    lo, hi = along.amin(2), along.amax(2)  # (M, A, 2)
    best = (hi - lo).prod(-1).argmin(-1)  # (M,)
    rows = torch.arange(len(xy))
    lo, hi, chosen = lo[rows, best], hi[rows, best], axes[best]  # (M, 2), (M, 2), (M, 2, 2)
    centre = mean[:, 0] + (chosen @ ((lo + hi) / 2)[..., None])[..., 0]
    return centre, chosen, (hi - lo) / 2


def cloud_extents(points: Tensor, present: Tensor) -> Extents:
    """The clouds' (M, P, 3) own boxes and minimum-area footprint rectangles."""
    lo, hi = points.amin(1), points.amax(1)
    low = torch.where(present[:, None], lo, torch.inf)
    high = torch.where(present[:, None], hi, -torch.inf)
    return Extents(low, high, *footprints(points[..., :2]), (lo + hi)[:, :2] / 2)


def box_extents(low: Tensor, high: Tensor) -> Extents:
    """Extents from boxes (M, 3) alone: axis-aligned footprint rectangles."""
    axes = torch.eye(2, dtype=low.dtype).expand(len(low), 2, 2)
    middle = ((low + high) / 2)[:, :2]
    return Extents(low, high, middle, axes, ((high - low) / 2)[:, :2], middle)


def least_growth(reach: Tensor, half: Tensor, short: Tensor) -> Tensor:
    """The growth g (M, 2) ≥ 0 of footprint rectangles' half-extents `half` (M, 2) that
    lengthens their axis-aligned halves by at least `short` (M, 2) ≥ 0 and leaves the least
    area: reach (M, 2, 2) is |axes| (an axis-aligned half is reach @ half). Tried: all of it on
    one axis, or on both solving reach @ g = short; reachᵀ @ short, always enough, is the
    fallback (on a rectangle turned 45° it grows both axes by √2 times what one needs)."""
    per_axis = short[..., :, None] / reach.clamp(min=1e-9)  # (M, 2 rows, 2 axes)
    one = per_axis.amax(1)  # (M, 2): the growth of axis j alone
    zero = torch.zeros_like(one[:, 0])
    (a, b), (c, d) = reach[:, 0].unbind(-1), reach[:, 1].unbind(-1)
    det = a * d - b * c
    flat = det.abs() < 1e-6  # turned 45°: the two axes grow the halves alike
    det = torch.where(flat, 1.0, det)
    both = torch.stack([d * short[:, 0] - b * short[:, 1], a * short[:, 1] - c * short[:, 0]], -1)
    both = torch.where(flat[:, None], torch.inf, both / det[:, None])
    candidates = torch.stack(
        [
            torch.stack([one[:, 0], zero], -1),
            torch.stack([zero, one[:, 1]], -1),
            both,
            (reach.transpose(1, 2) @ short[..., None])[..., 0],
        ],
        1,
    )  # (M, 4, 2)
    enough = (torch.einsum("mij,mcj->mci", reach, candidates) >= short[:, None] - 1e-7).all(-1)
    enough &= (candidates >= 0).all(-1) & candidates.isfinite().all(-1)
    area = torch.where(enough, (half[:, None] + candidates).prod(-1), torch.inf)
    return candidates[torch.arange(len(short)), area.argmin(-1)]


#: Points this close (m) above the extent decoder's box bottom do not shape the footprint: a
#: dilated mask's ring of table around the object's base lies there, and it fills the corners
#: of a turned object's axis-aligned box, so its rectangle came out as that box (packing-4-17
#: at kernel 5: 86 and 89 cm² for two boxes of 58 and 44).
RIM: Final = 0.01


def learned_extents(
    decoder: ExtentDecoder,
    detection: Detection,
    movable: np.ndarray,
    tops: Mapping[str, float],
) -> Extents:
    """The extent decoder's boxes of the present movable objects, read from the detection's
    encoded clouds (or as `detection.boxes` were, before the clouds were cut), each side where
    it differs from the cloud's box by more than TRIM (`model.extent.snap_to_cloud`); the
    other objects keep their clouds' boxes, with the top the map gives
    (`tops`: name → z, m) where it knows the surface (a dilated shelf's cloud reaches up to
    the objects on it and the wall behind).

    A movable object's footprint rectangle keeps its cloud's orientation (a box standing
    diagonally takes less room than its axis-aligned box): the minimum-area rectangle of the
    cloud's points within TRIM of the decoded box and more than RIM above its bottom (a dilated
    mask's stray points and the table around the object's base left out),
    centred on the box and grown where its axis-aligned extent falls short of the box's (an
    eroded mask, the side a partial view does not show)."""
    points, present = detection.scene.points[0], detection.scene.mask[0]
    cloud = cloud_extents(points, present)
    if detection.boxes is not None:  # read, and snapped, before the clouds were cut to them
        low, high = detection.boxes[:, 0], detection.boxes[:, 1]
    else:
        with torch.inference_mode():
            low, high = decoder(detection.features[0], points)
        low, high = snap_to_cloud(low, high, cloud.low, cloud.high)
    use = present & torch.as_tensor(movable)
    xy = points[..., :2]
    kept = ((xy >= low[:, None, :2] - TRIM) & (xy <= high[:, None, :2] + TRIM)).all(-1)
    above = kept & (points[..., 2] > low[:, None, 2] + RIM)
    kept = torch.where(above.any(-1, keepdim=True), above, kept)  # a flat object: all of it
    kept |= ~kept.any(-1, keepdim=True)  # a box that misses its cloud: the whole cloud
    # Left-out points move to the kept ones' mean, inside their hull: the rectangle is theirs.
    mean = (xy * kept[..., None]).sum(1) / kept.sum(1, keepdim=True)
    _, axes, half = footprints(torch.where(kept[..., None], xy, mean[:, None]))
    reach = (axes.abs() @ half[..., None])[..., 0]  # (M, 2) the rectangle's axis-aligned half
    half = half + least_growth(axes.abs(), half, ((high - low)[:, :2] / 2 - reach).clamp(min=0))
    centre = (low + high)[:, :2] / 2  # the rectangle's, and the anchor
    pick = use[:, None]
    high = torch.where(pick, high, cloud.high)
    for i, name in enumerate(detection.names):
        if name in tops and not bool(use[i]):
            high[i, 2] = tops[name]
    return Extents(
        torch.where(pick, low, cloud.low),
        high,
        torch.where(pick, centre, cloud.centre),
        torch.where(pick[..., None], axes, cloud.axes),
        torch.where(pick, half, cloud.half),
        torch.where(pick, centre, cloud.anchor),
    )


@dataclass(frozen=True, eq=False)
class OptimisationProblem:
    """A skeleton's steps over a detection, the goal facts to score and the thresholds;
    clearance: the gap (m) a placement must keep from every other movable object; checker:
    how a placement's collisions are judged (`CHECKERS`); extents: the objects' extents that
    the geometric checks, the bounds and the packing seed use (`EXTENTS`); scaling: the
    checkpoint's Platt scaling of the probabilities the goal score multiplies, if it has one;
    interpenetration: the checkpoint's interpenetration decoder, which the learned checker
    needs."""

    detection: Detection
    steps: tuple[StepSpec, ...]
    goal: tuple[Fact, ...]
    thresholds: FactThresholds
    movable: np.ndarray  # (M,) bool
    extents: Extents
    clearance: float = CLEARANCE
    checker: str = "geometric"
    scaling: ScoreScaling | None = None
    interpenetration: InterpenetrationDecoder | None = None

    @property
    def horizon(self) -> int:
        return len(self.steps)

    @property
    def drawers(self) -> np.ndarray:
        """(M,) bool: the objects the first observation's decoded is_drawer calls drawers."""
        drawers: np.ndarray = self.detection.relations.relation("is_drawer") > 0.5
        return drawers

    @property
    def shut_drawers(self) -> np.ndarray:
        """(M,) bool: the drawers the first observation's decoded drawer_open calls shut."""
        shut: np.ndarray = self.detection.relations.relation("drawer_open") <= 0.5
        return self.drawers & shut


def free_region(
    names: Sequence[str], low: np.ndarray, high: np.ndarray, target: str, surfaces: np.ndarray
) -> Region:
    """`target`'s observed footprint, cut to the camera (−y) side of every smaller surface above
    it that covers part of it, FRONT_STRIP deep: the table in front of the cupboard, not under
    it. A surface above with the same footprint (the high shelf over the low one) leaves the
    region whole.
    surfaces: (M,) bool."""
    t = list(names).index(target)
    lo, hi = low[t, :2].copy(), high[t, :2].copy()
    for s in np.flatnonzero(surfaces):
        if s == t or low[s, 2] <= high[t, 2]:
            continue
        overlaps = np.all(low[s, :2] < hi) and np.all(high[s, :2] > lo)
        covered = np.all(low[s, :2] <= lo + 0.05) and np.all(high[s, :2] >= hi - 0.05)
        if overlaps and not covered:
            hi[1] = min(hi[1], low[s, 1])
            # Within reach in front of the furniture, where the training data places objects.
            lo[1] = max(lo[1], hi[1] - FRONT_STRIP)
    return Region(lo, hi, float(high[t, 2]))


def build_problem(
    detection: Detection,
    steps: Sequence[PrimitiveStep],
    goal: Sequence[Fact],
    thresholds: FactThresholds,
    movable: np.ndarray,
    fixed_centres: Mapping[str, Sequence[float]],
    mapped_footprints: Mapping[str, tuple[np.ndarray, np.ndarray]],
    clearance: float = CLEARANCE,
    checker: str = "geometric",
    extents: Extents | None = None,
    scaling: ScoreScaling | None = None,
    interpenetration: InterpenetrationDecoder | None = None,
) -> OptimisationProblem:
    """StepSpecs for `steps`. fixed_centres: xy(z) of unobserved targets (the bin);
    mapped_footprints: xy lower and upper corners of surfaces the map knows (the shelves), which
    replace their clouds' footprints: a partial view shows only the part of a shelf that the
    shelf above and the cupboard's walls leave in sight; extents: the objects' (default: the
    clouds', `cloud_extents`)."""
    names = detection.names
    present = detection.scene.mask[0].numpy()
    if extents is None:
        extents = cloud_extents(detection.scene.points[0], detection.scene.mask[0])
    low, high = extents.low.numpy().astype(np.float64), extents.high.numpy().astype(np.float64)
    for i, name in enumerate(names):
        if present[i] and name in mapped_footprints:
            low[i, :2], high[i, :2] = mapped_footprints[name]
    surfaces = present & ~movable
    specs = []
    for step in steps:
        frames = [p.frame for p in step.parameters]
        region = None
        centre = None
        if step.target is not None and step.target in names and present[names.index(step.target)]:
            region = free_region(names, low, high, step.target, surfaces)
            centre = (region.low + region.high) / 2
        elif step.target is not None and step.target in fixed_centres:
            centre = np.asarray(fixed_centres[step.target], np.float64)[:2]
        elif "target" in frames:
            raise ValueError(f"{step}: target {step.target!r} is neither observed nor known")
        lo, hi = world_bounds(
            frames, [p.low for p in step.parameters], [p.high for p in step.parameters], centre
        )
        if region is not None and step.object in names:
            o = names.index(step.object)
            half = (high[o, :2] - low[o, :2]) / 2 + EDGE_MARGIN
            inner_lo, inner_hi = region.low + half, region.high - half
            # A region narrower than the object keeps its centre: the constraint will say why.
            narrow = inner_lo > inner_hi
            middle = (region.low + region.high) / 2
            inner_lo = np.where(narrow, middle, inner_lo)
            inner_hi = np.where(narrow, middle, inner_hi)
            lo[:2] = np.clip(lo[:2], inner_lo, inner_hi)
            hi[:2] = np.clip(hi[:2], inner_lo, inner_hi)
        specs.append(
            StepSpec(step.primitive, step.object, step.target, lo, hi, len(step.parameters), region)
        )
    assert all(s.low.shape == (MAX_PARAMETERS,) for s in specs)
    if checker not in CHECKERS:
        raise ValueError(f"constraints: unknown {checker!r}; known: {', '.join(CHECKERS)}")
    if checker != "geometric" and interpenetration is None:
        raise ValueError(
            f"constraints: {checker!r} needs the checkpoint's interpenetration decoder"
        )
    return OptimisationProblem(
        detection,
        tuple(specs),
        tuple(goal),
        thresholds,
        movable,
        extents,
        clearance,
        checker,
        scaling,
        interpenetration,
    )
