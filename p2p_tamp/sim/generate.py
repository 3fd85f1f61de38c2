"""Random scenes per task family (paper: Constrained Packing, Constrained Retrieval, Multi-object
Retrieval, Occluded Object Retrieval), each from an explicit ``np.random.Generator``.

* ``packing``: 1–6 objects on the table in front of a cupboard, to be shelved on ``shelf_low``.
  Tightness: the shelf width is chosen so the objects' bounding-box footprints cover PACKING_FILL
  of the shelf board's area (for a single object: the board is only 4 cm wider than it), and the free height under ``shelf_high`` exceeds the
  tallest object by only PACKING_HEADROOM. The geometric oracle
  (:func:`~p2p_tamp.sim.packing.pack_on_shelf`) must find a collision-free packing, else the
  shelf is widened by 10 % and the search repeated; the scene is only returned with a certificate.
* ``retrieval``: a target at the back of ``shelf_low`` with 1–4 blockers in front of it.
* ``multi-retrieval``: a bowl on ``shelf_low`` with one object inside, plus other shelf objects.
* ``drawer``: a cabinet with objects inside its drawer (open or closed), the rest on the table.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields, replace
from typing import Final

import numpy as np

from p2p_tamp.sim.camera import look_at_camera
from p2p_tamp.sim.environment import (
    PANEL,
    BinSpec,
    CabinetSpec,
    CupboardSpec,
    EnvironmentSpec,
    environment_parts,
)
from p2p_tamp.sim.geometry import BOWL_WALL, OBJECT_CLASSES, load_obj, quat_about_z, world_aabbs
from p2p_tamp.sim.packing import Placement, pack_on_shelf
from p2p_tamp.sim.scene import CameraSpec, Scene, SceneError, SceneObject, validate_scene
from p2p_tamp.vocabulary import MAX_OBJECTS

TASKS: Final = ("packing", "retrieval", "multi-retrieval", "drawer")
#: Fraction of the shelf area the packed footprints cover, sampled uniformly.
PACKING_FILL: Final = (0.35, 0.5)
#: Free height above the tallest packed object under shelf_high (m), sampled uniformly.
PACKING_HEADROOM: Final = (0.03, 0.07)
#: Classes that stand upright on a shelf (bowls only where a task asks for a container).
SHELF_CLASSES: Final = ("box", "cylinder", "cup", "mug", "mesh")
#: Number of meshes under pybullet_data/random_urdfs (000–999).
RANDOM_URDF_COUNT: Final = 1000
_PLACE_EPS: Final = 0.001  # start objects 1 mm above their support
_MAX_TRIES: Final = 200
#: The default view's distance (m), azimuth and elevation (degrees) from its target.
CAMERA_DISTANCE, CAMERA_AZIMUTH, CAMERA_ELEVATION = 1.35, 0.0, 28.0
#: The views' image width and height (pixels).
IMAGE_SIZE: Final = 256


@dataclass(frozen=True)
class SceneShift:
    """A packing scene drawn away from the training distribution (the generalization suite).

    Every field's default leaves the scene as the training generator draws it, with the same
    random draws, so a shifted scene k is the unshifted scene k with only the shift changed.
    size_scale: every object's size ×; camera_azimuth / camera_elevation: the view (degrees;
    training: 0 and 28 for every scene); shelf_height / shelf_depth: the cupboard's low shelf
    height and depth ranges (m; training: 0.25–0.35 and 0.28–0.36); meshes: every object is a
    mesh drawn from these files (relative to pybullet_data) instead of the training classes;
    start_offset: the table strip where the objects start is moved this far toward the camera
    (m; training places nothing nearer than 0.4 m in front of the cupboard); packing_fill: the
    range of the share of the shelf board the objects' footprints are drawn to cover (training:
    PACKING_FILL; higher is tighter, within the board's minimum width, the widest object + 4 cm);
    image_size: the camera's image width and height (pixels; training: IMAGE_SIZE). The mask
    noise's kernel is in pixels, so a larger image makes the same kernel a smaller share of
    each object.
    """

    size_scale: float = 1.0
    camera_azimuth: float = CAMERA_AZIMUTH
    camera_elevation: float = CAMERA_ELEVATION
    shelf_height: tuple[float, float] | None = None
    shelf_depth: tuple[float, float] | None = None
    meshes: tuple[str, ...] = ()
    start_offset: float = 0.0
    packing_fill: tuple[float, float] = PACKING_FILL
    image_size: int = IMAGE_SIZE

    def __post_init__(self) -> None:
        low, high = self.packing_fill
        if not 0.0 < low <= high < 1.0:
            raise ValueError(f"packing_fill: need 0 < low ≤ high < 1, got {self.packing_fill}")
        if not 32 <= self.image_size <= 2048:
            raise ValueError(f"image_size: need 32–2048 pixels, got {self.image_size}")


def shift_changes(shift: SceneShift) -> str:
    """The fields of `shift` that differ from the training distribution, as `name=value`."""
    default = SceneShift()
    return ", ".join(
        f"{f.name}={getattr(shift, f.name)!r}"
        for f in fields(SceneShift)
        if getattr(shift, f.name) != getattr(default, f.name)
    )


#: The generalization suite's shifts of 4-object constrained packing (the paper's appendix table
#: "Generalization to Unseen Scenarios"), each one change from the training distribution.
GENERALIZATION_SHIFTS: Final[dict[str, SceneShift]] = {
    "sizes": SceneShift(size_scale=1.3),
    "views": SceneShift(camera_azimuth=30.0, camera_elevation=42.0),
    "environments": SceneShift(shelf_height=(0.42, 0.48), shelf_depth=(0.40, 0.45)),
    "shapes": SceneShift(meshes=("bunny.obj", "stone.obj")),
    "poses": SceneShift(start_offset=0.2),
}


def random_scene(
    task: str, n_objects: int, rng: np.random.Generator, shift: SceneShift | None = None
) -> Scene:
    """A random, validated scene of ``task`` with ``n_objects`` movable objects.

    Valid counts: packing 1–6; retrieval 2–5 (target + 1–4 blockers); multi-retrieval 2–6 (bowl,
    the object in it, others); drawer 1–6. Raises ValueError for an unknown task or count.
    shift: draw a packing scene away from the training distribution (packing only).
    """
    if shift is not None and task != "packing":
        raise ValueError(f"{task}: scene shifts are defined for packing only")
    makers = {
        "packing": (_packing, 1, 6),
        "retrieval": (_retrieval, 2, 5),
        "multi-retrieval": (_multi_retrieval, 2, 6),
        "drawer": (_drawer, 1, 6),
    }
    if task not in makers:
        raise ValueError(f"unknown task {task!r}; known: {', '.join(TASKS)}")
    maker, lo, hi = makers[task]
    if not lo <= n_objects <= hi:
        raise ValueError(f"{task}: n_objects must be in [{lo}, {hi}], got {n_objects}")
    for _ in range(20):
        try:
            scene = _packing(n_objects, rng, shift) if shift else maker(n_objects, rng)
            validate_scene(scene, f"random {task} scene")
            return scene
        except (_Retry, SceneError):
            continue  # sampling got stuck or produced an overlap: draw again
    raise RuntimeError(f"could not generate a {task} scene with {n_objects} objects")


class _Retry(Exception):
    """Sampling got stuck; start the scene again."""


def random_object(
    cls: str, k: int, rng: np.random.Generator, meshes: Sequence[str] = ()
) -> SceneObject:
    """An object of class ``cls`` named ``<cls>_<k>`` with a random size and colour, at the origin.
    meshes: the files a ``mesh`` is drawn from (default: pybullet_data's random_urdfs)."""
    if cls == "box":
        size = (rng.uniform(0.04, 0.09), rng.uniform(0.04, 0.09), rng.uniform(0.05, 0.14))
    elif cls in ("cylinder", "cup"):
        d = rng.uniform(0.04, 0.08) if cls == "cylinder" else rng.uniform(0.05, 0.08)
        size = (d, d, rng.uniform(0.06, 0.14) if cls == "cylinder" else rng.uniform(0.06, 0.1))
    elif cls == "bowl":
        d = rng.uniform(0.12, 0.16)
        size = (d, d, rng.uniform(0.05, 0.07))
    elif cls == "mug":
        s = rng.uniform(0.6, 1.0)
        size = (0.082 * s, 0.121633 * s, 0.1 * s)
    elif cls == "mesh" and meshes:
        mesh = meshes[int(rng.integers(len(meshes)))]
        data = load_obj(mesh)
        extent = data.upper - data.lower
        return _mesh_object(mesh, extent, k, rng)
    elif cls == "mesh":
        while True:  # a few shipped meshes are broken (NaN vertices): draw another
            mesh = f"random_urdfs/{int(rng.integers(RANDOM_URDF_COUNT)):03d}"
            mesh = f"{mesh}/{mesh[-3:]}.obj"
            try:
                data = load_obj(mesh)
            except ValueError:
                continue
            extent = data.upper - data.lower
            if max(extent[0], extent[1]) > 0:
                break
        return _mesh_object(mesh, extent, k, rng)
    else:
        raise ValueError(f"unknown object class {cls!r}; known: {', '.join(OBJECT_CLASSES)}")
    sx, sy, sz = (float(v) for v in size)
    return SceneObject(f"{cls}_{k}", cls, (sx, sy, sz), (0.0, 0.0, 0.0), color=_color(rng))


def _mesh_object(mesh: str, extent: np.ndarray, k: int, rng: np.random.Generator) -> SceneObject:
    """Mesh ``mesh`` (bounding-box extent (3,) in its file) scaled to 5–9 cm across in xy."""
    s = rng.uniform(0.05, 0.09) / max(extent[0], extent[1])
    sx, sy, sz = (float(max(e * s, 0.02)) for e in extent)
    return SceneObject(
        f"mesh_{k}", "mesh", (sx, sy, sz), (0.0, 0.0, 0.0), mesh=mesh, color=_color(rng)
    )


def _color(rng: np.random.Generator) -> tuple[float, float, float, float]:
    r, g, b = (float(v) for v in rng.uniform(0.15, 0.95, size=3))
    return (r, g, b, 1.0)


def _random_objects(
    n: int, rng: np.random.Generator, classes: tuple[str, ...], meshes: Sequence[str] = ()
) -> list[SceneObject]:
    counts: dict[str, int] = {}
    out = []
    for _ in range(n):
        cls = classes[int(rng.integers(len(classes)))]
        counts[cls] = counts.get(cls, 0) + 1
        out.append(random_object(cls, counts[cls], rng, meshes))
    return out


def _renamed(objs: list[SceneObject]) -> list[SceneObject]:
    """Renumber names per class in list order (``box_1``, ``box_2``, ``cup_1``...)."""
    counts: dict[str, int] = {}
    out = []
    for o in objs:
        counts[o.cls] = counts.get(o.cls, 0) + 1
        out.append(replace(o, name=f"{o.cls}_{counts[o.cls]}"))
    return out


def _footprint(obj: SceneObject, yaw: float) -> np.ndarray:
    """(2,) half extents in x, y of ``obj`` turned by ``yaw``."""
    _, hi = world_aabbs(
        np.zeros((1, 3)), np.asarray(quat_about_z(yaw))[None], np.asarray(obj.size)[None]
    )
    return np.asarray(hi[0, :2])


def _scatter(
    objs: list[SceneObject],
    lo: tuple[float, float],
    hi: tuple[float, float],
    z_support: float,
    rng: np.random.Generator,
    taken: list[tuple[np.ndarray, np.ndarray]] | None = None,
    yaw_range: float = math.pi,
) -> list[SceneObject]:
    """Place ``objs`` at random non-overlapping (AABB + 1 cm) spots in the rectangle lo–hi."""
    rects = list(taken or [])
    out = []
    for obj in objs:
        for _ in range(_MAX_TRIES):
            yaw = float(rng.uniform(-yaw_range, yaw_range))
            half = _footprint(obj, yaw)
            if np.any(np.asarray(hi) - np.asarray(lo) < 2 * half):
                continue
            xy = rng.uniform(np.asarray(lo) + half, np.asarray(hi) - half)
            r_lo, r_hi = xy - half - 0.01, xy + half + 0.01
            if any(np.all(r_lo < o_hi) and np.all(o_lo < r_hi) for o_lo, o_hi in rects):
                continue
            rects.append((r_lo, r_hi))
            z = z_support + obj.size[2] / 2 + _PLACE_EPS
            out.append(
                replace(
                    obj, position=(float(xy[0]), float(xy[1]), z), orientation=quat_about_z(yaw)
                )
            )
            break
        else:
            raise _Retry
    return out


def _random_cupboard(
    rng: np.random.Generator, width: float | None = None, gap: float | None = None
) -> CupboardSpec:
    low = float(rng.uniform(0.25, 0.35))
    thickness = 0.02
    gap = float(rng.uniform(0.18, 0.25)) if gap is None else gap
    return CupboardSpec(
        centre=(0.0, 0.0),
        width=float(rng.uniform(0.45, 0.65)) if width is None else width,
        depth=float(rng.uniform(0.28, 0.36)),
        low_height=low,
        high_height=low + gap + thickness,
        thickness=thickness,
    )


def _bin_beside(cup: CupboardSpec) -> BinSpec:
    return BinSpec(
        centre=(cup.centre[0] - cup.width / 2 - 0.35, cup.front_y - 0.2), size=(0.3, 0.3, 0.15)
    )


def cupboard_camera(
    cup: CupboardSpec,
    azimuth: float = CAMERA_AZIMUTH,
    elevation: float = CAMERA_ELEVATION,
    size: int = IMAGE_SIZE,
) -> CameraSpec:
    """The default view: 1.35 m in front of and 28° above a point between the cupboard's open
    front and the table strip, so both shelf tops, the gap and the start area are visible
    (azimuth and elevation in degrees: another view of the same point), `size` pixels square."""
    target = (cup.centre[0], cup.front_y - 0.1, cup.low_height * 0.8)
    return look_at_camera(target, CAMERA_DISTANCE, azimuth, elevation, width=size, height=size)


def _table_strip(cup: CupboardSpec) -> tuple[tuple[float, float], tuple[float, float]]:
    """The table area in front of the cupboard where objects start."""
    cx = cup.centre[0]
    return (cx - 0.3, cup.front_y - 0.35), (cx + 0.3, cup.front_y - 0.06)


def _with_table_segment(env: EnvironmentSpec, n_objects: int) -> EnvironmentSpec:
    segments = n_objects + sum(
        p.segment for p in environment_parts(replace(env, table_segment=True))
    )
    return replace(env, table_segment=segments <= MAX_OBJECTS)


def _packing(n: int, rng: np.random.Generator, shift: SceneShift | None = None) -> Scene:
    shift = shift or SceneShift()
    classes = ("mesh",) if shift.meshes else SHELF_CLASSES
    k = shift.size_scale
    objs = [
        replace(o, size=(o.size[0] * k, o.size[1] * k, o.size[2] * k))
        for o in _random_objects(n, rng, classes, shift.meshes)
    ]
    gap = max(o.size[2] for o in objs) + float(rng.uniform(*PACKING_HEADROOM))
    # The objects' bounding-box footprints cover a share in packing_fill of the shelf board.
    area = sum(o.size[0] * o.size[1] for o in objs)
    probe = _shifted_cupboard(_random_cupboard(rng, width=0.5, gap=gap), shift, rng)
    fill = float(rng.uniform(*shift.packing_fill))
    width = max(area / (fill * probe.depth), max(max(o.size[:2]) for o in objs) + 0.04)
    for _ in range(8):
        cup = replace(probe, width=float(width))
        env = _with_table_segment(EnvironmentSpec(cupboard=cup, bin=_bin_beside(cup)), n)
        lo, hi = _table_strip(cup)
        lo, hi = (lo[0], lo[1] - shift.start_offset), (hi[0], hi[1] - shift.start_offset)
        placed = _scatter(objs, lo, hi, 0.0, rng)
        camera = cupboard_camera(
            cup, shift.camera_azimuth, shift.camera_elevation, shift.image_size
        )
        scene = Scene(tuple(placed), env, camera, name="packing")
        if pack_on_shelf(scene, rng=rng) is not None:
            return scene
        width *= 1.1
    raise _Retry


def _shifted_cupboard(
    cup: CupboardSpec, shift: SceneShift, rng: np.random.Generator
) -> CupboardSpec:
    """``cup`` with the shift's shelf height and depth (drawn after the training draws)."""
    if shift.shelf_height is not None:
        low = float(rng.uniform(*shift.shelf_height))
        cup = replace(cup, low_height=low, high_height=cup.high_height - cup.low_height + low)
    if shift.shelf_depth is not None:
        cup = replace(cup, depth=float(rng.uniform(*shift.shelf_depth)))
    return cup


def packing_certificate(scene: Scene) -> tuple[Placement, ...] | None:
    """The oracle's collision-free packing of every object on ``shelf_low`` (None if not found)."""
    return pack_on_shelf(scene)


def _retrieval(n: int, rng: np.random.Generator) -> Scene:
    cup = _random_cupboard(rng)
    objs = _random_objects(n, rng, SHELF_CLASSES)
    objs = [o for o in objs if o.size[2] < cup.gap - 0.02] or objs[:1]
    if len(objs) < n or any(o.size[2] >= cup.gap - 0.02 for o in objs):
        raise _Retry
    target, blockers = objs[0], objs[1:]
    cx, cy = cup.centre
    back = cy + cup.depth / 2
    yaw = float(rng.uniform(-0.3, 0.3))
    half = _footprint(target, yaw)
    tx = float(
        rng.uniform(cx - cup.width / 2 + half[0] + 0.01, cx + cup.width / 2 - half[0] - 0.01)
    )
    ty = back - half[1] - 0.01
    z = cup.low_height + target.size[2] / 2 + _PLACE_EPS
    target = replace(target, position=(tx, ty, z), orientation=quat_about_z(yaw))
    t_lo = np.array([tx, ty]) - half - 0.01
    t_hi = np.array([tx, ty]) + half + 0.01
    # Blockers stand wholly in front of the target's box (so behind(target, blocker) holds) and
    # within 0.12 m of it sideways, between the shelf's front edge and the target.
    lo = (max(cx - cup.width / 2, tx - 0.12 - 0.05), cup.front_y + 0.005)
    hi = (min(cx + cup.width / 2, tx + 0.12 + 0.05), float(t_lo[1]))
    placed = _scatter(blockers, lo, hi, cup.low_height, rng, [(t_lo, t_hi)], yaw_range=0.4)
    env = _with_table_segment(EnvironmentSpec(cupboard=cup, bin=_bin_beside(cup)), n)
    return Scene(tuple(_renamed([target, *placed])), env, cupboard_camera(cup), name="retrieval")


def _multi_retrieval(n: int, rng: np.random.Generator) -> Scene:
    cup = _random_cupboard(rng)
    bowl = random_object("bowl", 1, rng)
    inner_d = bowl.size[0] - 2 * BOWL_WALL - 0.02
    cls = ("box", "cup", "cylinder")[int(rng.integers(3))]
    item = random_object(cls, 1, rng)
    d = float(rng.uniform(0.035, min(0.06, inner_d / math.sqrt(2))))
    h = float(rng.uniform(0.04, min(0.1, cup.gap - bowl.size[2])))
    item = replace(item, size=(d, d, h))
    cx, cy = cup.centre
    bx = float(
        rng.uniform(
            cx - cup.width / 2 + bowl.size[0] / 2 + 0.01,
            cx + cup.width / 2 - bowl.size[0] / 2 - 0.01,
        )
    )
    by = float(
        rng.uniform(
            cup.front_y + bowl.size[1] / 2 + 0.01, cy + cup.depth / 2 - bowl.size[1] / 2 - 0.01
        )
    )
    bz = cup.low_height + bowl.size[2] / 2 + _PLACE_EPS
    bowl = replace(bowl, position=(bx, by, bz))
    iz = bz - bowl.size[2] / 2 + BOWL_WALL + h / 2 + _PLACE_EPS
    item = replace(
        item, position=(bx, by, iz), orientation=quat_about_z(float(rng.uniform(-0.5, 0.5)))
    )
    half = np.asarray(bowl.size[:2]) / 2
    taken = [(np.array([bx, by]) - half - 0.01, np.array([bx, by]) + half + 0.01)]
    others = [o for o in _random_objects(n - 2, rng, SHELF_CLASSES) if o.size[2] < cup.gap - 0.02]
    if len(others) < n - 2:
        raise _Retry
    lo = (cx - cup.width / 2, cup.front_y)
    hi = (cx + cup.width / 2, cy + cup.depth / 2)
    placed = _scatter(others, lo, hi, cup.low_height, rng, taken, yaw_range=0.5)
    env = _with_table_segment(EnvironmentSpec(cupboard=cup, bin=_bin_beside(cup)), n)
    objs = _renamed([bowl, item, *placed])
    return Scene(tuple(objs), env, cupboard_camera(cup), name="multi-retrieval")


def _drawer(n: int, rng: np.random.Generator) -> Scene:
    cab = CabinetSpec(
        centre=(0.0, 0.0),
        width=float(rng.uniform(0.35, 0.5)),
        depth=float(rng.uniform(0.3, 0.4)),
        height=float(rng.uniform(0.16, 0.24)),
        opening=0.0,
        max_opening=0.0,
    )
    cab = replace(cab, max_opening=0.8 * cab.depth)
    opened = bool(rng.random() < 0.5)
    cab = replace(cab, opening=float(rng.uniform(0.1, cab.max_opening)) if opened else 0.0)
    inner_h = cab.drawer_size[2] - PANEL - 0.01
    n_in = int(rng.integers(1, min(n, 3) + 1))
    objs = [o for o in _random_objects(n, rng, ("box", "cylinder", "cup", "mesh"))]
    inside = [replace(o, size=(o.size[0], o.size[1], min(o.size[2], inner_h))) for o in objs[:n_in]]
    dx, dy, dz = cab.drawer_size
    ox, oy, oz = cab.drawer_origin
    oy -= cab.opening
    floor = oz - dz / 2 + PANEL
    lo = (ox - dx / 2 + PANEL, oy - dy / 2 + PANEL)
    hi = (ox + dx / 2 - PANEL, oy + dy / 2 - PANEL)
    placed_in = _scatter(inside, lo, hi, floor, rng, yaw_range=0.5)
    front = cab.centre[1] - cab.depth / 2 - cab.max_opening - 0.05
    taken = [
        (
            np.array([cab.centre[0] - cab.width / 2, front]),
            np.array([cab.centre[0] + cab.width / 2, 1.0]),
        )
    ]
    outside = _scatter(
        objs[n_in:],
        (cab.centre[0] - 0.45, front - 0.35),
        (cab.centre[0] + 0.45, front),
        0.0,
        rng,
        taken,
    )
    env = EnvironmentSpec(
        cupboard=None,
        cabinet=cab,
        bin=BinSpec(centre=(cab.centre[0] - 0.85, front - 0.1)),
    )
    env = _with_table_segment(env, n)
    target = (cab.centre[0], front - 0.05, cab.height / 2)
    camera = look_at_camera(target, 1.25, 0.0, 40.0)
    return Scene(tuple(_renamed([*placed_in, *outside])), env, camera, name="drawer")
