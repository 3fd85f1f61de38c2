"""The known map: the fixed parts of the workspace (table, shelf boards, drawer, bin) as
axis-aligned boxes, world frame, metres. A robot knows its furniture; the planner reads the map
for the facts no cloud shows (an object on a table the camera does not segment), for the shelf
boards' footprints, and for the centres of targets it does not observe (the bin).

`map.json`, written by `p2p observe` or by hand::

    {"format": "p2p_tamp.map/1",
     "boxes": [{"name": "shelf_low", "class": "shelf", "centre": [x, y, z], "size": [sx, sy, sz]},
               ...]}

name: the problem's object it is (or any name for a part the domain never names); class: one of
MAP_CLASSES; centre: the box's centre (m, world frame, z up); size: its full extents along the
world axes (m, each > 0). A surface's top is centre z + size z / 2.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

import numpy as np

MAP_FORMAT: Final = "p2p_tamp.map/1"
#: Classes of map boxes. table and shelf are support surfaces (on(x, s) from their top);
#: drawer, bin, cabinet and frame are parts the planner only locates.
MAP_CLASSES: Final = ("table", "shelf", "drawer", "bin", "cabinet", "frame")
SUPPORT_CLASSES: Final = ("table", "shelf")
#: Largest extent (m) a map box may have: the workspace is a few metres across.
MAX_EXTENT: Final = 10.0


class ObservationError(ValueError):
    """An observation or map file is malformed: names the file and the field."""

    def __init__(self, path: Path | str, message: str) -> None:
        super().__init__(f"{path}: {message}")
        self.path, self.detail = str(path), message

    def __reduce__(self) -> tuple[type[ObservationError], tuple[str, str]]:
        return (type(self), (self.path, self.detail))


@dataclass(frozen=True)
class MapBox:
    """One fixed part: centre (3,) and full size (3,), world frame, metres."""

    name: str
    cls: str
    centre: tuple[float, float, float]
    size: tuple[float, float, float]

    @property
    def top(self) -> float:
        """z (m) of the box's top face."""
        return self.centre[2] + self.size[2] / 2

    def footprint(self) -> tuple[np.ndarray, np.ndarray]:
        """xy lower and upper corners (2,) each, world frame, metres."""
        half = np.divide(self.size[:2], 2)
        return np.subtract(self.centre[:2], half), np.add(self.centre[:2], half)


@dataclass(frozen=True)
class SceneMap:
    """The map's boxes, each name once."""

    boxes: tuple[MapBox, ...]

    def __post_init__(self) -> None:
        names = [b.name for b in self.boxes]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise ValueError(f"boxes: {', '.join(twice)} named more than once")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(b.name for b in self.boxes)

    def get(self, name: str) -> MapBox | None:
        return next((b for b in self.boxes if b.name == name), None)

    def supports(self) -> tuple[MapBox, ...]:
        """The support surfaces (table, shelves)."""
        return tuple(b for b in self.boxes if b.cls in SUPPORT_CLASSES)

    def centres(self) -> dict[str, tuple[float, float, float]]:
        """name → centre (3,), world frame (targets the camera need not show, the bin)."""
        return {b.name: b.centre for b in self.boxes}

    def shelf_footprints(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """name → xy lower and upper corners of the shelf boards."""
        return {b.name: b.footprint() for b in self.boxes if b.cls == "shelf"}

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": MAP_FORMAT,
            "boxes": [
                {"name": b.name, "class": b.cls, "centre": list(b.centre), "size": list(b.size)}
                for b in self.boxes
            ],
        }

    def save(self, path: Path | str) -> None:
        """One box a line, as a person would write it."""
        data = self.to_dict()
        boxes = ",\n  ".join(json.dumps(b) for b in data["boxes"])
        Path(path).write_text(f'{{"format": "{MAP_FORMAT}",\n "boxes": [\n  {boxes}\n ]}}\n')

    @classmethod
    def from_dict(cls, data: Any) -> SceneMap:
        """ValueError naming the field (e.g. ``boxes[2].size[1]``) on malformed input."""
        if not isinstance(data, dict):
            raise ValueError("must be a JSON object")
        unknown = sorted(set(data) - {"format", "boxes"})
        if unknown:
            raise ValueError(f"unknown keys {unknown}; known: format, boxes")
        if data.get("format") != MAP_FORMAT:
            raise ValueError(f"format: must be {MAP_FORMAT!r}, got {data.get('format')!r}")
        boxes = data.get("boxes")
        if not isinstance(boxes, list):
            raise ValueError("boxes: must be a list")
        return cls(tuple(_box(item, f"boxes[{i}]") for i, item in enumerate(boxes)))

    @classmethod
    def load(cls, path: Path | str) -> SceneMap:
        """Read and validate `map.json`; ObservationError naming the file and the field."""
        try:
            text = Path(path).read_text()
        except (OSError, UnicodeDecodeError) as error:
            raise ObservationError(path, f"cannot read: {error}") from None
        try:
            data = json.loads(text)
        except json.JSONDecodeError as error:
            raise ObservationError(path, f"line {error.lineno}: not JSON: {error.msg}") from None
        try:
            return cls.from_dict(data)
        except ValueError as error:
            raise ObservationError(path, str(error)) from None


def _box(item: Any, where: str) -> MapBox:
    if not isinstance(item, dict):
        raise ValueError(f"{where}: must be an object")
    keys = {"name", "class", "centre", "size"}
    if set(item) != keys:
        missing, extra = sorted(keys - set(item)), sorted(set(item) - keys)
        raise ValueError(f"{where}: missing keys {missing}, unknown keys {extra}")
    name, kind = item["name"], item["class"]
    if not isinstance(name, str) or not name:
        raise ValueError(f"{where}.name: must be a non-empty string")
    if kind not in MAP_CLASSES:
        raise ValueError(f"{where}.class: must be one of {', '.join(MAP_CLASSES)}, got {kind!r}")
    centre = _numbers(item["centre"], f"{where}.centre", -MAX_EXTENT, MAX_EXTENT)
    size = _numbers(item["size"], f"{where}.size", 0.0, MAX_EXTENT)
    for i, v in enumerate(size):
        if v <= 0.0:
            raise ValueError(f"{where}.size[{i}]: must be positive (m), got {v:g}")
    return MapBox(name, kind, (centre[0], centre[1], centre[2]), (size[0], size[1], size[2]))


def _numbers(value: Any, where: str, low: float, high: float) -> tuple[float, ...]:
    if not isinstance(value, list) or len(value) != 3:
        raise ValueError(f"{where}: must be a list of 3 numbers (m)")
    out = []
    for i, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ValueError(f"{where}[{i}]: must be a finite number (m), got {v!r}")
        if not low <= v <= high:
            raise ValueError(f"{where}[{i}]: must be in [{low:g}, {high:g}] m, got {v:g}")
        out.append(float(v))
    return tuple(out)
