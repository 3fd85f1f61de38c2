"""The fixed environment: table, a two-layer cupboard, a cabinet with a drawer, a bin.

Layout conventions (world frame, metres, z up): the robot and the default camera stand on the −y
side looking towards +y, so "front" is −y and "behind" is +y. The table top is the plane z = 0.
Every environment part is a set of axis-aligned boxes in its own frame; the same boxes build the
PyBullet bodies, the cabinet URDF and the fcl objects, so simulation and geometry queries agree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Final

from p2p_tamp.sim.geometry import Piece

#: Names of the environment parts. Shelves, drawer and table are segments (they get clouds).
SHELF_LOW: Final = "shelf_low"
SHELF_HIGH: Final = "shelf_high"
TABLE: Final = "table"
DRAWER: Final = "drawer_1"
BIN: Final = "bin_1"
#: Non-segment structure: rendered and collided with, never named in predicates.
CUPBOARD_FRAME: Final = "cupboard_frame"
CABINET: Final = "cabinet_1"

#: Panel thickness of the cupboard walls, cabinet and drawer (m).
PANEL: Final = 0.015
#: Gap between drawer and cabinet on each side, so the prismatic joint never rubs (m).
DRAWER_CLEARANCE: Final = 0.004
#: Height of the drawer's side and back walls above its floor (m).
DRAWER_WALL: Final = 0.06
#: Half size of the table slab in x and y, and its thickness (m).
TABLE_HALF: Final = 1.5
TABLE_THICKNESS: Final = 0.05
#: Sanity bounds on part dimensions (m), so nothing degenerate or huge reaches fcl or PyBullet:
#: a part stands on the table, so none is wider than it.
MIN_SIZE: Final = 0.001
MAX_PART_SIZE: Final = 2 * TABLE_HALF


@dataclass(frozen=True)
class CupboardSpec:
    """A cupboard with two horizontal layers (``shelf_low`` and ``shelf_high``).

    ``centre`` (x, y) of the shelves; ``width`` (x) and ``depth`` (y) of each shelf board;
    ``low_height`` / ``high_height``: z of the top faces of the two boards; ``thickness`` of a board.
    A plinth fills the space under ``shelf_low``, side walls and a back wall close the cupboard.
    """

    centre: tuple[float, float] = (0.0, 0.0)
    width: float = 0.6
    depth: float = 0.3
    low_height: float = 0.3
    high_height: float = 0.55
    thickness: float = 0.02

    @property
    def gap(self) -> float:
        """Free height between the top of ``shelf_low`` and the bottom of ``shelf_high`` (m)."""
        return self.high_height - self.thickness - self.low_height

    @property
    def front_y(self) -> float:
        """y of the open front edge of the shelves."""
        return self.centre[1] - self.depth / 2


@dataclass(frozen=True)
class CabinetSpec:
    """A cabinet standing on the table with one drawer sliding towards −y on a prismatic joint.

    ``centre`` (x, y) and outer ``width``, ``depth``, ``height`` of the cabinet; ``opening``: the
    drawer's current joint position (m, 0 = closed); ``max_opening``: the joint's upper limit.
    """

    centre: tuple[float, float] = (0.75, 0.0)
    width: float = 0.4
    depth: float = 0.35
    height: float = 0.2
    opening: float = 0.0
    max_opening: float = 0.25

    @property
    def drawer_size(self) -> tuple[float, float, float]:
        """Outer size (x, y, z) of the drawer box (front panel included)."""
        return (
            self.width - 2 * PANEL - 2 * DRAWER_CLEARANCE,
            self.depth - PANEL,
            self.height - 2 * PANEL - 2 * DRAWER_CLEARANCE,
        )

    @property
    def drawer_origin(self) -> tuple[float, float, float]:
        """World position of the drawer link frame (its box centre) when the drawer is closed."""
        _, dy, dz = self.drawer_size
        return (
            self.centre[0],
            self.centre[1] - self.depth / 2 + dy / 2,
            PANEL + DRAWER_CLEARANCE + dz / 2,
        )


@dataclass(frozen=True)
class BinSpec:
    """An open box on the table to toss objects into. ``size`` is its outer (x, y, z)."""

    centre: tuple[float, float] = (-0.7, -0.3)
    size: tuple[float, float, float] = (0.3, 0.3, 0.15)


@dataclass(frozen=True)
class EnvironmentSpec:
    """Which fixed parts a scene has. The table is always there; the rest is optional."""

    cupboard: CupboardSpec | None = CupboardSpec()
    cabinet: CabinetSpec | None = None
    bin: BinSpec | None = None
    #: Whether the table is a named segment (it costs one of the MAX_OBJECTS slots).
    table_segment: bool = True

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary."""
        out: dict[str, Any] = {"table_segment": self.table_segment}
        for key in ("cupboard", "cabinet", "bin"):
            part = getattr(self, key)
            out[key] = None if part is None else {k: _jsonable(v) for k, v in vars(part).items()}
        return out

    @classmethod
    def from_dict(cls, data: Any) -> EnvironmentSpec:
        """Inverse of :meth:`to_dict`; ValueError naming the entry on malformed input.

        Missing part fields take their defaults; every number must be finite and every part
        buildable (:func:`check_environment`).
        """
        if not isinstance(data, dict):
            raise ValueError(f"must be an object, got {show(data)}")
        kinds: dict[str, type] = {"cupboard": CupboardSpec, "cabinet": CabinetSpec, "bin": BinSpec}
        unknown = sorted(set(data) - {*kinds, "table_segment"})
        if unknown:
            raise ValueError(f"unknown environment keys {unknown}")
        parts: dict[str, Any] = {}
        for key, kind in kinds.items():
            value = data.get(key)
            parts[key] = None if value is None else _part_from_dict(kind, key, value)
        table_segment = data.get("table_segment", True)
        if not isinstance(table_segment, bool):
            raise ValueError(f"table_segment: must be true or false, got {show(table_segment)}")
        env = cls(
            cupboard=parts["cupboard"],
            cabinet=parts["cabinet"],
            bin=parts["bin"],
            table_segment=table_segment,
        )
        check_environment(env)
        return env


def _part_from_dict(kind: type, key: str, value: Any) -> Any:
    """A part spec from its JSON object; each field's default says its shape (number or list)."""
    if not isinstance(value, dict):
        raise ValueError(f"{key}: must be an object or null, got {show(value)}")
    defaults = {f.name: f.default for f in fields(kind)}
    unknown = sorted(set(value) - set(defaults))
    if unknown:
        raise ValueError(f"{key}: unknown keys {unknown}; known: {', '.join(defaults)}")
    kwargs: dict[str, Any] = {}
    for name, item in value.items():
        default, what = defaults[name], f"{key}.{name}"
        if isinstance(default, tuple):
            kwargs[name] = number_list(item, len(default), what)
        else:
            kwargs[name] = finite_number(item, what)
    return kind(**kwargs)


def show(value: Any, limit: int = 40) -> str:
    """A short one-line repr of ``value`` for error messages (a file may hold anything)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def finite_number(value: Any, what: str) -> float:
    """``value`` as a float if it is a finite JSON number; ValueError naming ``what`` otherwise."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{what}: must be a number, got {show(value)}")
    try:
        number = float(value)
    except OverflowError:  # an integer literal beyond float range
        number = math.inf
    if not math.isfinite(number):
        raise ValueError(f"{what}: must be finite, got {show(value)}")
    return number


def number_list(value: Any, n: int, what: str) -> tuple[float, ...]:
    """``value`` as ``n`` finite floats if it is a list of ``n`` numbers; ValueError otherwise."""
    if not isinstance(value, list | tuple) or len(value) != n:
        raise ValueError(f"{what}: expected a list of {n} numbers, got {show(value)}")
    return tuple(finite_number(v, f"{what}[{i}]") for i, v in enumerate(value))


def in_range(value: float, what: str, low: float, high: float) -> None:
    """ValueError naming ``what`` unless ``low <= value <= high`` (NaN is never in range)."""
    if not low <= value <= high:
        raise ValueError(f"{what}: must be in [{low:g}, {high:g}], got {show(value)}")


def _on_table(centre: tuple[float, ...], what: str) -> None:
    if len(centre) != 2:
        raise ValueError(f"{what}: expected 2 numbers, got {show(centre)}")
    for i, v in enumerate(centre):
        in_range(v, f"{what}[{i}]", -TABLE_HALF, TABLE_HALF)


def check_environment(env: EnvironmentSpec) -> None:
    """Raise ValueError naming the entry (e.g. ``cabinet.width``) unless every part is buildable.

    Parts stand on the table; sizes leave room for the panels and boards built from them (a
    negative or NaN box must never reach fcl, which can crash on one); heights are in order.
    """
    cup = env.cupboard
    if cup is not None:
        _on_table(cup.centre, "cupboard.centre")
        in_range(cup.width, "cupboard.width", MIN_SIZE, MAX_PART_SIZE)
        in_range(cup.depth, "cupboard.depth", MIN_SIZE, MAX_PART_SIZE)
        in_range(cup.thickness, "cupboard.thickness", MIN_SIZE, MAX_PART_SIZE)
        # A plinth fills the space under the low board, and the boards must not touch.
        in_range(cup.low_height, "cupboard.low_height", cup.thickness + MIN_SIZE, MAX_PART_SIZE)
        low = cup.low_height + cup.thickness + MIN_SIZE
        in_range(cup.high_height, "cupboard.high_height", low, MAX_PART_SIZE)
    cab = env.cabinet
    if cab is not None:
        _on_table(cab.centre, "cabinet.centre")
        # Two side panels, two drawer walls and the clearances across; front and back panels deep;
        # floor, top, clearances and the drawer's walls high.
        wide = 4 * PANEL + 2 * DRAWER_CLEARANCE + MIN_SIZE
        in_range(cab.width, "cabinet.width", wide, MAX_PART_SIZE)
        in_range(cab.depth, "cabinet.depth", 2 * PANEL + MIN_SIZE, MAX_PART_SIZE)
        high = 2 * PANEL + 2 * DRAWER_CLEARANCE + DRAWER_WALL
        in_range(cab.height, "cabinet.height", high, MAX_PART_SIZE)
        in_range(cab.max_opening, "cabinet.max_opening", 0.0, cab.depth)
        in_range(cab.opening, "cabinet.opening", 0.0, cab.max_opening)
    box = env.bin
    if box is not None:
        _on_table(box.centre, "bin.centre")
        if len(box.size) != 3:
            raise ValueError(f"bin.size: expected 3 numbers, got {show(box.size)}")
        for i, v in enumerate(box.size):
            in_range(v, f"bin.size[{i}]", 2 * PANEL + MIN_SIZE, MAX_PART_SIZE)
    if not isinstance(env.table_segment, bool):
        raise ValueError(f"table_segment: must be true or false, got {show(env.table_segment)}")


def _jsonable(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


@dataclass(frozen=True)
class EnvPart:
    """One fixed environment body.

    ``pieces`` are boxes in the part frame, which sits at ``origin`` (world, identity orientation);
    ``size`` is the part's local bounding box, centred on the origin. ``segment``: gets a cloud and
    a row in the predicate arrays. ``support``: height of its supporting face above its bottom.
    """

    name: str
    cls: str
    origin: tuple[float, float, float]
    size: tuple[float, float, float]
    pieces: tuple[Piece, ...]
    segment: bool
    support: float


def _box(centre: tuple[float, float, float], size: tuple[float, float, float]) -> Piece:
    return Piece("box", (size[0] / 2, size[1] / 2, size[2] / 2), centre)


def _single_box(name: str, cls: str, lower: tuple[float, ...], upper: tuple[float, ...]) -> EnvPart:
    centre = tuple((lo + hi) / 2 for lo, hi in zip(lower, upper, strict=True))
    size = tuple(hi - lo for lo, hi in zip(lower, upper, strict=True))
    c3 = (centre[0], centre[1], centre[2])
    s3 = (size[0], size[1], size[2])
    return EnvPart(name, cls, c3, s3, (_box((0.0, 0.0, 0.0), s3),), True, s3[2])


def _open_box(size: tuple[float, float, float], floor: float, wall: float) -> tuple[Piece, ...]:
    """A floor and four walls of an open-topped box of outer ``size``, centred on the origin."""
    sx, sy, sz = size
    return (
        _box((0.0, 0.0, -sz / 2 + floor / 2), (sx, sy, floor)),
        _box((-sx / 2 + wall / 2, 0.0, 0.0), (wall, sy, sz)),
        _box((sx / 2 - wall / 2, 0.0, 0.0), (wall, sy, sz)),
        _box((0.0, -sy / 2 + wall / 2, 0.0), (sx - 2 * wall, wall, sz)),
        _box((0.0, sy / 2 - wall / 2, 0.0), (sx - 2 * wall, wall, sz)),
    )


def cupboard_parts(spec: CupboardSpec) -> tuple[EnvPart, ...]:
    """``shelf_low``, ``shelf_high`` and the (non-segment) frame of a cupboard."""
    cx, cy = spec.centre
    hw, hd, t = spec.width / 2, spec.depth / 2, spec.thickness
    low = _single_box(
        SHELF_LOW,
        "shelf",
        (cx - hw, cy - hd, spec.low_height - t),
        (cx + hw, cy + hd, spec.low_height),
    )
    high = _single_box(
        SHELF_HIGH,
        "shelf",
        (cx - hw, cy - hd, spec.high_height - t),
        (cx + hw, cy + hd, spec.high_height),
    )
    top = spec.high_height + 0.25
    frame_size = (spec.width + 2 * PANEL, spec.depth + PANEL, top)
    origin = (cx, cy + PANEL / 2, top / 2)
    fx, fy, fz = frame_size
    plinth_h = spec.low_height - t
    pieces = (
        _box((0.0, -PANEL / 2, -fz / 2 + plinth_h / 2), (spec.width, spec.depth, plinth_h)),
        _box((-fx / 2 + PANEL / 2, 0.0, 0.0), (PANEL, fy, fz)),
        _box((fx / 2 - PANEL / 2, 0.0, 0.0), (PANEL, fy, fz)),
        _box((0.0, fy / 2 - PANEL / 2, 0.0), (spec.width, PANEL, fz)),
    )
    frame = EnvPart(CUPBOARD_FRAME, "frame", origin, frame_size, pieces, False, 0.0)
    return (low, high, frame)


def table_part(segment: bool) -> EnvPart:
    """The table slab; its top face is z = 0."""
    part = _single_box(
        TABLE, "table", (-TABLE_HALF, -TABLE_HALF, -TABLE_THICKNESS), (TABLE_HALF, TABLE_HALF, 0.0)
    )
    return EnvPart(part.name, part.cls, part.origin, part.size, part.pieces, segment, part.support)


def bin_part(spec: BinSpec) -> EnvPart:
    """The toss bin (not a segment: it is a toss target, not an observed object)."""
    origin = (spec.centre[0], spec.centre[1], spec.size[2] / 2)
    return EnvPart(BIN, "bin", origin, spec.size, _open_box(spec.size, PANEL, PANEL), False, PANEL)


def cabinet_parts(spec: CabinetSpec) -> tuple[EnvPart, EnvPart]:
    """The cabinet shell (non-segment) and the drawer (segment) at the closed position.

    The drawer's ``origin`` is its closed pose; the joint moves it by ``-opening`` along y.
    """
    w, d, h = spec.width, spec.depth, spec.height
    origin = (spec.centre[0], spec.centre[1], h / 2)
    shell = (
        _box((0.0, PANEL / 2, -h / 2 + PANEL / 2), (w, d - PANEL, PANEL)),
        _box((0.0, PANEL / 2, h / 2 - PANEL / 2), (w, d - PANEL, PANEL)),
        _box((-w / 2 + PANEL / 2, PANEL / 2, 0.0), (PANEL, d - PANEL, h - 2 * PANEL)),
        _box((w / 2 - PANEL / 2, PANEL / 2, 0.0), (PANEL, d - PANEL, h - 2 * PANEL)),
        _box((0.0, d / 2 - PANEL / 2, 0.0), (w - 2 * PANEL, PANEL, h - 2 * PANEL)),
    )
    cabinet = EnvPart(CABINET, "cabinet", origin, (w, d, h), shell, False, 0.0)
    dx, dy, dz = spec.drawer_size
    drawer_pieces = (
        _box((0.0, 0.0, -dz / 2 + PANEL / 2), (dx, dy, PANEL)),  # floor
        _box((0.0, -dy / 2 + PANEL / 2, 0.0), (w - 2 * DRAWER_CLEARANCE, PANEL, h)),  # front
        _box(
            (-dx / 2 + PANEL / 2, PANEL / 2, -dz / 2 + DRAWER_WALL / 2),
            (PANEL, dy - PANEL, DRAWER_WALL),
        ),
        _box(
            (dx / 2 - PANEL / 2, PANEL / 2, -dz / 2 + DRAWER_WALL / 2),
            (PANEL, dy - PANEL, DRAWER_WALL),
        ),
        _box(
            (0.0, dy / 2 - PANEL / 2, -dz / 2 + DRAWER_WALL / 2),
            (dx - 2 * PANEL, PANEL, DRAWER_WALL),
        ),
    )
    # The drawer's predicate box is its tray (floor + walls), not the tall front panel, so that
    # "inside" means "in the tray" (official inside test: z within the box, +0.14 m above).
    tray_size = (dx, dy, DRAWER_WALL)
    tray_offset = -dz / 2 + DRAWER_WALL / 2
    drawer_origin = spec.drawer_origin
    drawer = EnvPart(
        DRAWER,
        "drawer",
        (drawer_origin[0], drawer_origin[1], drawer_origin[2] + tray_offset),
        tray_size,
        tuple(
            Piece(p.kind, p.dims, (p.offset[0], p.offset[1], p.offset[2] - tray_offset))
            for p in drawer_pieces
        ),
        True,
        PANEL,
    )
    return cabinet, drawer


def environment_parts(env: EnvironmentSpec) -> tuple[EnvPart, ...]:
    """All fixed parts, segments first in the canonical order (shelves, drawer, table)."""
    parts: list[EnvPart] = []
    if env.cupboard is not None:
        parts.extend(cupboard_parts(env.cupboard))
    if env.cabinet is not None:
        parts.extend(cabinet_parts(env.cabinet))
    parts.append(table_part(env.table_segment))
    if env.bin is not None:
        parts.append(bin_part(env.bin))
    return tuple(sorted(parts, key=lambda p: not p.segment))


def _urdf_link(name: str, pieces: tuple[Piece, ...], mass: float, rgba: str) -> str:
    blocks = []
    for p in pieces:
        size = " ".join(f"{2 * d:.6f}" for d in p.dims)
        xyz = " ".join(f"{v:.6f}" for v in p.offset)
        geometry = f'<origin xyz="{xyz}"/><geometry><box size="{size}"/></geometry>'
        blocks.append(
            f"<visual>{geometry}<material name='m'><color rgba='{rgba}'/></material></visual>"
        )
        blocks.append(f"<collision>{geometry}</collision>")
    inertia = '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>'
    return (
        f'<link name="{name}"><inertial><mass value="{mass}"/>{inertia}</inertial>'
        + "".join(blocks)
        + "</link>"
    )


def cabinet_urdf(spec: CabinetSpec) -> str:
    """URDF text of the cabinet (fixed base) with its drawer on a prismatic joint along −y.

    The base link frame is the cabinet centre; the joint frame puts the drawer's tray box centre
    at its closed position, so joint position = opening (m).
    """
    cabinet, drawer = cabinet_parts(spec)
    rel = tuple(d - c for d, c in zip(drawer.origin, cabinet.origin, strict=True))
    xyz = " ".join(f"{v:.6f}" for v in rel)
    return (
        '<?xml version="1.0"?><robot name="cabinet">'
        + _urdf_link("cabinet", cabinet.pieces, 0.0, "0.55 0.4 0.3 1")
        + _urdf_link("drawer", drawer.pieces, 1.0, "0.7 0.55 0.35 1")
        + '<joint name="drawer_joint" type="prismatic"><parent link="cabinet"/>'
        + f'<child link="drawer"/><origin xyz="{xyz}"/><axis xyz="0 -1 0"/>'
        + f'<limit lower="0" upper="{spec.max_opening:.6f}" effort="1000" velocity="1"/>'
        + "</joint></robot>"
    )
