"""State estimation in one place: clouds + the map + the problem's objects and static facts →
detected facts → the symbolic state the proposers plan from, in memory.

* the clouds: an observation's segments in its order, then each object of the problem that it
  does not name: a shelf board of the map with a cloud of its top face, a movable object as not
  seen; clouds remembered from earlier (`memory`) stand in for
  objects not seen now; with an extent decoder, each movable object's cloud is cut to the box
  the decoder reads from it, or stretched to fill it (:func:`crop_to_extents`), and each
  support surface's cut to its map box, an eroded shelf board's replaced by its top face from
  the map (:func:`crop_to_map`); a shelf board the view shows only in part is completed from
  the map;
* the detected facts: the model's relations above the checkpoint's thresholds
  (:func:`~p2p_tamp.detect.detector.detect`);
* the map's facts: on(x, s) for a map surface s that no cloud shows (the table in the largest
  scenes), and inside(x, d) + hidden(x) for a movable object no cloud shows when exactly one
  drawer is detected (the one place it can be out of sight);
* a movable object that the detected and the map's facts leave resting on nothing: its
  likeliest support (:func:`likeliest_support`);
* the problem's static facts (hand-empty, container), which no camera shows.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Final

import numpy as np
import torch

from p2p_tamp.detect.detector import Detection, detect
from p2p_tamp.model.extent import TRIM, ExtentDecoder, snap_to_cloud
from p2p_tamp.model.rd_model import RDModel
from p2p_tamp.perception.clouds import SceneClouds, sample_points
from p2p_tamp.perception.completion import complete_surface, surface_cloud
from p2p_tamp.perception.scene_map import MapBox, SceneMap
from p2p_tamp.symbolic.facts import FactThresholds, fact_value
from p2p_tamp.symbolic.records import Fact, SymbolicState
from p2p_tamp.translate import SceneTensors

#: The predicates that say what an object rests on or in.
SUPPORTS: Final = ("on", "inside")
#: A cloud whose lowest point is this close to a map surface's top rests on it (m).
SUPPORT_GAP: Final = 0.02
#: How far (m) outside the extent decoder's box a cloud's points are kept by `crop_to_extents`.
CROP_MARGIN: Final = 0.005
#: A crop that would keep fewer points than this keeps the whole cloud: the box missed it.
MIN_CROPPED: Final = 8
#: Least share of a shelf board's top that its cloud's xy box covers for `crop_to_map` to keep
#: it (exact clouds cover 0.90–0.98 on packing, retrieval and multi-retrieval scenes; eroded
#: ones at kernel 5 from 0.64, at kernel 10 from 0.33).
SHOWN_SHARE: Final = 0.8
#: How far (m) outside its map box a support surface's cloud is kept by `crop_to_map` (an exact
#: shelf board's cloud reaches 3 mm above its box, the table's 5 mm).
MAP_MARGIN: Final = 0.01


def type_masks(names: tuple[str, ...], objects: Mapping[str, str]) -> tuple[np.ndarray, np.ndarray]:
    """(M,) bool movable and drawer masks for segment `names`, from the problem's object types
    (name → type)."""
    movable = np.array([objects.get(n) == "movable" for n in names], bool)
    drawers = np.array([objects.get(n) == "drawer" for n in names], bool)
    return movable, drawers


def with_unnamed(
    clouds: SceneClouds,
    scene_map: SceneMap,
    objects: Mapping[str, str],
    rng: np.random.Generator,
) -> SceneClouds:
    """`clouds` with a slot appended for each object of the problem that the observation does
    not name: a shelf board of the map gets a cloud of its box's top face
    (`perception.completion.surface_cloud`), a movable object a not-seen slot."""
    p = clouds.points.shape[1]
    names, points, seen = list(clouds.names), [clouds.points], [clouds.valid]
    for name, kind in objects.items():
        if name in names:
            continue
        box = scene_map.get(name)
        if kind == "movable":
            cloud, shown = np.zeros((p, 3), np.float32), False
        elif box is not None and box.cls == "shelf":
            cloud, shown = surface_cloud(*box.footprint(), box.top, p, rng), True
        else:
            continue
        names.append(name)
        points.append(cloud[None])
        seen.append(np.array([shown]))
    extra = len(names) - len(clouds.names)
    if not extra:
        return clouds
    return SceneClouds(
        tuple(names),
        np.concatenate(points),
        np.concatenate([clouds.visible_pixels, np.zeros(extra, np.int64)]),
        np.concatenate(seen),
    )


def crop_to_extents(
    model: RDModel,
    decoder: ExtentDecoder,
    points: np.ndarray,
    use: np.ndarray,
    rng: np.random.Generator,
    margin: float = CROP_MARGIN,
    surfaces: Sequence[MapBox] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Clouds (M, P, 3) world frame with each `use` (M,) bool one cut to the box the extent
    decoder reads from it (snapped to the cloud's own sides within TRIM,
    `model.extent.snap_to_cloud`), grown by `margin` (m), and resampled to P points
    (`perception.clouds.sample_points`), and the boxes (M, 2, 3) lower and upper corners: those
    where `use`, each cloud's own elsewhere. surfaces: stretch only the clouds whose box stands
    on one of these (`standing_on`; None: every one).

    A dilated mask's cloud takes in the table and the wall behind the object and a neighbour's
    side, which the relation decoder and the dynamics misread (the shipped delta's predicted
    feasibility F1 on held-out kernel-5 transitions rises from 0.52 to 0.86 with it:
    `p2p eval-model --crop`); the decoder was trained on such clouds to find the object's box in
    them. An eroded cloud lies inside its box: it is stretched to fill it (`_fill_box`). The
    boxes are the decoder's reading of the clouds as observed, the kind it was trained on: read
    again from the cut clouds they come out centimetres larger, and the cut clouds' sides lie up
    to `margin` outside them."""
    boxes = np.stack([points.min(1), points.max(1)], 1)
    rows = np.flatnonzero(use)
    if not len(rows):
        return points.copy(), boxes
    clouds = torch.from_numpy(np.ascontiguousarray(points[rows]))
    with torch.inference_mode():
        low, high = decoder(model.encode_clouds(clouds), clouds)
    raw = torch.from_numpy(boxes[rows])
    low, high = snap_to_cloud(low, high, raw[:, 0], raw[:, 1])
    boxes[rows, 0], boxes[rows, 1] = low.numpy(), high.numpy()
    cut = _crop(points, rows, low.numpy() - margin, high.numpy() + margin, rng)
    if surfaces is not None:
        rows = rows[[standing_on(boxes[i], surfaces) for i in rows]]
    return _fill_box(cut, rows, boxes[rows, 0], boxes[rows, 1], margin), boxes


def standing_on(box: np.ndarray, surfaces: Sequence[MapBox]) -> bool:
    """Whether `box` (2, 3) lower and upper corners, world frame, stands on one of `surfaces`:
    its bottom within SUPPORT_GAP of the surface's top, its centre over the surface.

    Only such an object's cloud is stretched to its box: a drawer's or a bin's walls hide the
    sides of what is inside, as they did in the training data (an object in an open drawer
    shows its top alone), and a cloud of the top stretched down to the drawer's floor misled the
    dynamics by 9.5 cm on drawer-4-44."""
    centre = box.mean(0)
    for surface in surfaces:
        low, high = surface.footprint()
        over = bool(np.all(centre[:2] >= low) and np.all(centre[:2] <= high))
        if over and abs(float(box[0, 2]) - surface.top) <= SUPPORT_GAP:
            return True
    return False


def _fill_box(
    points: np.ndarray, rows: np.ndarray, low: np.ndarray, high: np.ndarray, margin: float
) -> np.ndarray:
    """`points` (M, P, 3) with each of `rows` (R,) that lies inside its box `low`, `high`
    (R, 3) grown by `margin` (m) stretched along each axis whose sides lie more than TRIM inside
    the box until they reach it (the other sides stay where they are).

    An eroded mask keeps a sliver of the object: at kernel 10 a box's cloud can start 5 cm
    above the table and be 1 cm wide. The relation decoder reads support from the base, so it
    found the object on nothing (no skeleton could move it); a placement that puts the
    decoder's box on a shelf left the cloud floating above it (on(·, shelf) never scored as
    reached); and the footprint rectangle, fitted to the sliver, was grown to the box without
    its orientation. An exact cloud's sides lie within TRIM of its box but for the back a
    partial view leaves out (under 1.1 cm in nine objects of ten on packing-4)."""
    out = points.copy()
    for k, i in enumerate(rows):
        v_low, v_high = out[i].min(0), out[i].max(0)
        if (v_low < low[k] - margin).any() or (v_high > high[k] + margin).any():
            continue  # the box missed the cloud (`_crop` kept it whole)
        span = v_high - v_low
        grow_low, grow_high = v_low - low[k] > TRIM, high[k] - v_high > TRIM
        stretch = (grow_low | grow_high) & (span > 0)  # (3,) the axes to stretch along
        if stretch.any():
            new_low = np.where(grow_low, low[k], v_low)
            new_high = np.where(grow_high, high[k], v_high)
            scale = (new_high - new_low) / np.where(stretch, span, 1.0)
            out[i] = np.where(stretch, new_low + (out[i] - v_low) * scale, out[i])
    return out


def crop_to_map(
    points: np.ndarray,
    use: np.ndarray,
    names: tuple[str, ...],
    scene_map: SceneMap,
    rng: np.random.Generator,
    margin: float = MAP_MARGIN,
) -> np.ndarray:
    """Clouds (M, P, 3) world frame with each `use` (M,) bool one that the map knows as a
    support surface (a shelf board, the table) cut to its map box grown by `margin` (m), and
    resampled to P points; a shelf board's cut cloud whose xy box covers less than SHOWN_SHARE
    of the board is replaced by the board's top face from the map
    (`perception.completion.surface_cloud`).

    A dilated shelf's cloud takes in the table below it and the wall behind, which the relation
    decoder reads as the objects on the table being on the shelf. An eroded one keeps a patch
    of the board's top without its front edge, on which the decoder finds nothing placed on
    the shelf: packing-4-16 at kernel 10 had no plan scoring ε_s, and planned at 0.97 with the
    board's exact cloud or its top face from the map."""
    boxes = {b.name: b for b in scene_map.supports()}
    rows = np.array([i for i in np.flatnonzero(use) if names[i] in boxes], np.int64)
    centre = np.array([boxes[names[i]].centre for i in rows], np.float32).reshape(-1, 3)
    half = np.array([boxes[names[i]].size for i in rows], np.float32).reshape(-1, 3) / 2
    out = _crop(points, rows, centre - half - margin, centre + half + margin, rng)
    for i in rows:
        board = boxes[names[i]]
        if board.cls != "shelf":
            continue
        low, high = board.footprint()
        shown = np.clip(
            np.minimum(out[i, :, :2].max(0), high) - np.maximum(out[i, :, :2].min(0), low), 0, None
        )
        if shown.prod() < SHOWN_SHARE * (high - low).prod():
            out[i] = surface_cloud(low, high, board.top, out.shape[1], rng)
    return out


def _crop(
    points: np.ndarray,
    rows: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    rng: np.random.Generator,
) -> np.ndarray:
    """`points` (M, P, 3) with each of `rows` (R,) cut to its box `low`, `high` (R, 3) and
    resampled to P points; a cloud all inside, or with fewer than MIN_CROPPED points inside,
    is kept as it is."""
    out = points.copy()
    for k, i in enumerate(rows):
        kept = points[i][((points[i] >= low[k]) & (points[i] <= high[k])).all(-1)]
        if MIN_CROPPED <= len(kept) < len(points[i]):
            out[i] = sample_points(kept, points.shape[1], rng)
    return out


def detect_scene(
    model: RDModel,
    thresholds: FactThresholds,
    clouds: SceneClouds,
    scene_map: SceneMap,
    objects: Mapping[str, str],
    rng: np.random.Generator,
    memory: Mapping[str, np.ndarray] | None = None,
    crop: ExtentDecoder | None = None,
) -> Detection:
    """Encode `clouds` once and detect facts. memory: clouds (P, 3) of objects seen earlier,
    used where `clouds` does not show them now; rng: for completing shelf boards and cropping;
    crop: an extent decoder; with it each movable object's cloud seen now is first cut to its
    box, and stretched to fill it if it stands on a surface of the map (`crop_to_extents`; a
    remembered cloud went through this when it was seen), then each support surface's cloud is
    cut to its map box (`crop_to_map`)."""
    clouds = with_unnamed(clouds, scene_map, objects, rng)
    points, seen = clouds.points.copy(), clouds.valid.copy()
    present = seen.copy()
    for i, name in enumerate(clouds.names):
        if not present[i] and memory is not None and name in memory:
            points[i], present[i] = memory[name], True
    movable, drawers = type_masks(clouds.names, objects)
    boxes = None
    if crop is not None:  # a remembered cloud was cut when it was seen
        surfaces = scene_map.supports()
        points, boxes = crop_to_extents(model, crop, points, seen & movable, rng, surfaces=surfaces)
        points = crop_to_map(points, present & ~movable, clouds.names, scene_map, rng)
    object_points = points[present & movable].reshape(-1, 3)
    shelves = scene_map.shelf_footprints()
    for i, name in enumerate(clouds.names):
        if present[i] and name in shelves:
            points[i] = complete_surface(points[i], *shelves[name], object_points, rng)
    scene = SceneTensors.from_clouds(clouds.names, points, present)
    detection = detect(model, thresholds, scene, movable, drawers)
    return detection if boxes is None else replace(detection, boxes=torch.from_numpy(boxes))


def map_support_facts(
    names: tuple[str, ...],
    points: np.ndarray,
    present: np.ndarray,
    scene_map: SceneMap,
    objects: Mapping[str, str],
    facts: set[Fact],
) -> set[Fact]:
    """on(x, s) for surfaces s of the map: a present movable object with no detected support in
    `facts` whose cloud's bottom lies within SUPPORT_GAP of s's top and whose centre is over s's
    footprint (the table the camera does not segment in the largest scenes).
    points (M, P, 3) world frame; present (M,) bool."""
    supported = {f.args[0] for f in facts if f.predicate in SUPPORTS}
    movable, _ = type_masks(names, objects)
    out: set[Fact] = set()
    for box in scene_map.supports():
        for i, name in enumerate(names):
            if not (present[i] and movable[i]) or name in supported:
                continue
            if standing_on(np.stack([points[i].min(0), points[i].max(0)]), (box,)):
                out.add(Fact("on", (name, box.name)))
    return out


def likeliest_support(
    detection: Detection, objects: Mapping[str, str], facts: set[Fact]
) -> set[Fact]:
    """For each present movable object with no support in `facts` (detected or the map's), its
    most probable on/inside fact over the other present objects, below threshold as it is: an
    object the camera sees rests on something, and a proposer cannot move one that rests on
    nothing. The mask of an object half hidden behind another, or one eroded to a sliver above
    its base, can leave every support below threshold."""
    names, present = detection.names, detection.scene.mask[0].numpy()
    supported = {f.args[0] for f in facts if f.predicate in SUPPORTS}
    movable, _ = type_masks(names, objects)
    chances = {p: fact_value(p, detection.relations.relation) for p in SUPPORTS}  # (M, M) each
    out: set[Fact] = set()
    for a in np.flatnonzero(present & movable):
        if names[a] in supported:
            continue
        others = [b for b in np.flatnonzero(present) if b != a]
        if others:
            p, b = max(
                ((p, b) for p in SUPPORTS for b in others), key=lambda pb: chances[pb[0]][a, pb[1]]
            )
            out.add(Fact(p, (names[a], names[b])))
    return out


def hidden_object_facts(
    names: tuple[str, ...], present: np.ndarray, objects: Mapping[str, str], facts: set[Fact]
) -> set[Fact]:
    """inside(x, d) and hidden(x) for each movable object of the problem that no cloud shows,
    when exactly one drawer is detected (closed, or opened too little to show its back): the
    only place a named object can be out of sight. A prior of the planner (what the robot last
    saw), not a detection; a plan that needs x is made up to the step that opens the drawer
    (further) and continued once x is seen."""
    drawers = {f.args[0] for f in facts if f.predicate in ("closed", "opened")}
    if len(drawers) != 1:
        return set()
    (drawer,) = drawers
    hidden = unseen_objects(names, present, objects)
    return {Fact("inside", (n, drawer)) for n in hidden} | {Fact("hidden", (n,)) for n in hidden}


def unseen_objects(
    names: tuple[str, ...], present: np.ndarray, objects: Mapping[str, str]
) -> list[str]:
    """The problem's movable objects that no cloud (nor memory) shows; present (M,) bool."""
    visible = {n for n, ok in zip(names, present, strict=True) if ok}
    return [n for n, t in objects.items() if t == "movable" and n not in visible]


@dataclass(frozen=True)
class StateFacts:
    """The symbolic state and where its facts came from."""

    state: SymbolicState
    #: the problem's movable objects that no cloud shows and no fact explains (nothing of the
    #: plan may move them)
    unexplained: tuple[str, ...]


def symbolic_state(
    detection: Detection,
    scene_map: SceneMap,
    objects: Mapping[str, str],
    static: frozenset[Fact],
    *,
    feasibility_facts: bool = True,
    true_facts: frozenset[Fact] | None = None,
) -> StateFacts:
    """The state the proposers plan from: the detected facts, the map's facts and `static`;
    `true_facts` instead of the detected and map facts for a privileged method (the oracle).
    feasibility_facts False leaves Blocking out (Points2Plans−Feasibility)."""
    names, present = detection.names, detection.scene.mask[0].numpy()
    if true_facts is not None:
        facts = set(true_facts)
    else:
        facts = {f.fact for f in detection.facts}
        points = detection.scene.points[0].numpy()
        facts |= map_support_facts(names, points, present, scene_map, objects, facts)
        facts |= likeliest_support(detection, objects, facts)
        facts |= hidden_object_facts(names, present, objects, facts)
    if not feasibility_facts:
        facts = {f for f in facts if f.predicate != "blocking"}
    hidden = {f.args[0] for f in facts if f.predicate == "hidden"}
    unexplained = tuple(n for n in unseen_objects(names, present, objects) if n not in hidden)
    return StateFacts(SymbolicState(frozenset(facts) | static), unexplained)
