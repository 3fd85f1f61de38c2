"""An observation: what a robot has at one moment, in one of two forms, with the known map.

* **clouds**: per segment, its points (N_i, 3) float32, world frame, metres, any N_i ≥
  MIN_SEGMENT_POINTS (the planner samples the model's 128 itself), or N_i = 0 for an object the
  robot knows but does not see now (shut in a drawer);
* **raw**: depth (H, W) z-depth in metres, a label image (H, W) (−1 background, else an index
  into ``names``), the pinhole intrinsics and the (4, 4) world_from_camera pose (OpenCV axes);
  perception (mask noise, cleaning, 128-point sampling) runs on it as on the simulator's render.

Files (`observation.npz`, no pickle, beside `map.json`, :mod:`~p2p_tamp.perception.scene_map`):

=====================  ==========  =======  ============================================
field                  shape       dtype    meaning
=====================  ==========  =======  ============================================
names                  (M,)        str      segment i's object (the problem's name)
counts                 (M,)        int      clouds form: points of segment i (0: not seen)
points                 (ΣN_i, 3)   float32  clouds form: the segments' points, in order;
                                            world frame, metres
depth                  (H, W)      float    raw form: z-depth along the optical axis (m);
                                            ≤ 0, non-finite or ≥ max_depth: no return
labels                 (H, W)      int      raw form: −1 background, i: names[i]
intrinsics             (4,)        float    raw form: fx, fy, cx, cy (pixels)
world_from_camera      (4, 4)      float    raw form: rigid transform, OpenCV camera axes
max_depth              ()          float    raw form: the far clip (m)
=====================  ==========  =======  ============================================
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

import numpy as np

from p2p_tamp.perception.camera import PinholeIntrinsics
from p2p_tamp.perception.cleaning import MaskCleaning
from p2p_tamp.perception.clouds import SceneClouds, sample_points, segment_clouds
from p2p_tamp.perception.scene_map import ObservationError, SceneMap
from p2p_tamp.vocabulary import POINTS_PER_OBJECT

__all__ = [
    "MIN_SEGMENT_POINTS",
    "DepthView",
    "Observation",
    "ObservationError",
    "load_observation",
    "observation_clouds",
    "save_observation",
]

#: Fewest points a seen segment may have (a plane needs three); fewer valid pixels in a raw
#: segment and it counts as not seen.
MIN_SEGMENT_POINTS: Final = 3
OBSERVATION_FILE: Final = "observation.npz"
MAP_FILE: Final = "map.json"
#: How far (m) a world point may lie from the origin: a workspace is metres across.
MAX_COORDINATE: Final = 100.0


@dataclass(frozen=True, eq=False)
class DepthView:
    """One depth image with its labels and camera (see the module docstring for the fields)."""

    depth: np.ndarray
    labels: np.ndarray
    intrinsics: PinholeIntrinsics
    world_from_camera: np.ndarray
    max_depth: float

    def check(self, names: tuple[str, ...]) -> None:
        """ValueError naming the field unless the view is well formed for `names`."""
        depth, labels = self.depth, self.labels
        if depth.ndim != 2 or not np.issubdtype(depth.dtype, np.floating):
            raise ValueError(f"depth: must be (H, W) float, got {depth.shape} {depth.dtype}")
        if labels.shape != depth.shape:
            raise ValueError(f"labels: shape {labels.shape} differs from depth's {depth.shape}")
        if not np.issubdtype(labels.dtype, np.integer):
            raise ValueError(f"labels: must be integers, got {labels.dtype}")
        if labels.size and (labels.min() < -1 or labels.max() >= len(names)):
            raise ValueError(f"labels: values must be −1 or index names (0..{len(names) - 1})")
        h, w = depth.shape
        intr = self.intrinsics
        if (intr.height, intr.width) != (h, w):
            raise ValueError(f"intrinsics: for {intr.width}×{intr.height}, depth is {w}×{h}")
        for key in ("fx", "fy", "cx", "cy"):
            value = getattr(intr, key)
            if not np.isfinite(value) or (key in ("fx", "fy") and value <= 0):
                raise ValueError(f"intrinsics: {key} must be finite (and focal lengths > 0)")
        pose = self.world_from_camera
        if pose.shape != (4, 4) or not np.all(np.isfinite(pose)):
            raise ValueError("world_from_camera: must be a finite (4, 4) matrix")
        rot = pose[:3, :3]
        rigid = np.allclose(rot @ rot.T, np.eye(3), atol=1e-4) and np.linalg.det(rot) > 0
        if not rigid or not np.allclose(pose[3], (0, 0, 0, 1)):
            raise ValueError(
                "world_from_camera: must be a rigid transform (rotation, then 0 0 0 1)"
            )
        if not np.isfinite(self.max_depth) or self.max_depth <= 0:
            raise ValueError(f"max_depth: must be positive and finite (m), got {self.max_depth}")


@dataclass(frozen=True, eq=False)
class Observation:
    """names (M,); exactly one of clouds (M arrays (N_i, 3) float32, world frame, metres) and
    view (a DepthView whose labels index names); the map of the fixed parts; source names where
    it came from in error messages. Validated on construction (ValueError naming the field)."""

    names: tuple[str, ...]
    clouds: tuple[np.ndarray, ...] | None
    view: DepthView | None
    scene_map: SceneMap
    source: str = "observation"

    def __post_init__(self) -> None:
        names = self.names
        for i, name in enumerate(names):
            if not isinstance(name, str) or not name:
                raise ValueError(f"names[{i}]: must be a non-empty string")
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise ValueError(f"names: {', '.join(twice)} named more than once")
        if (self.clouds is None) == (self.view is None):
            raise ValueError("needs exactly one of clouds (counts, points) and a depth view")
        if self.view is not None:
            self.view.check(names)
            return
        assert self.clouds is not None
        if len(self.clouds) != len(names):
            raise ValueError(f"counts: {len(self.clouds)} segments for {len(names)} names")
        for name, cloud in zip(names, self.clouds, strict=True):
            if cloud.ndim != 2 or cloud.shape[1] != 3:
                raise ValueError(f"points of {name}: must be (N, 3), got {cloud.shape}")
            if not np.issubdtype(cloud.dtype, np.floating):
                raise ValueError(f"points of {name}: must be floats, got {cloud.dtype}")
            if 0 < len(cloud) < MIN_SEGMENT_POINTS:
                raise ValueError(
                    f"points of {name}: {len(cloud)} points, fewer than the "
                    f"{MIN_SEGMENT_POINTS} a seen segment needs (0 for not seen)"
                )
            bad = ~np.all(np.isfinite(cloud), axis=1) | np.any(np.abs(cloud) > MAX_COORDINATE, 1)
            if bad.any():
                raise ValueError(
                    f"points of {name}: row {int(np.flatnonzero(bad)[0])} is not a finite "
                    f"point within {MAX_COORDINATE:g} m"
                )

    @classmethod
    def from_clouds(
        cls, clouds: Mapping[str, np.ndarray], scene_map: SceneMap, source: str = "observation"
    ) -> Observation:
        """From object name → (N, 3) points, world frame, metres (in slot order)."""
        arrays = tuple(np.asarray(c, np.float32).reshape(-1, 3) for c in clouds.values())
        return cls(tuple(clouds), arrays, None, scene_map, source)

    @property
    def form(self) -> str:
        return "raw" if self.view is not None else "clouds"


def observation_clouds(
    observation: Observation,
    rng: np.random.Generator,
    *,
    mask_kernel: int = 0,
    cleaning: MaskCleaning | None = None,
    kinds: Mapping[str, str] | None = None,
) -> SceneClouds:
    """Perception: the observation's per-object clouds (M, 128, 3) float32, world frame; objects
    not seen are flagged invalid. Mask noise and cleaning act on masks, so only on the raw form
    (ValueError otherwise)."""
    view = observation.view
    if view is not None:
        return segment_clouds(
            view.depth,
            view.labels,
            view.intrinsics,
            view.world_from_camera,
            observation.names,
            rng,
            mask_kernel=mask_kernel,
            cleaning=cleaning,
            kinds=kinds,
            max_depth=view.max_depth,
            on_empty="flag",
            min_points=MIN_SEGMENT_POINTS,
        )
    if mask_kernel or cleaning is not None:
        raise ValueError(
            f"{observation.source}: mask noise and mask cleaning need the raw form "
            "(depth and labels), not clouds"
        )
    assert observation.clouds is not None
    m = len(observation.names)
    points = np.zeros((m, POINTS_PER_OBJECT, 3), np.float32)
    counts = np.array([len(c) for c in observation.clouds], np.int64)
    for i, cloud in enumerate(observation.clouds):
        if len(cloud):
            points[i] = sample_points(cloud, POINTS_PER_OBJECT, rng)
    return SceneClouds(observation.names, points, counts, counts > 0)


def save_observation(observation: Observation, folder: Path | str) -> Path:
    """Write `observation.npz` and `map.json` into `folder`; returns the npz's path."""
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    arrays: dict[str, Any] = {"names": np.array(observation.names, dtype=np.str_)}
    if observation.view is not None:
        view, intr = observation.view, observation.view.intrinsics
        arrays |= {
            "depth": view.depth.astype(np.float32),
            "labels": view.labels.astype(np.int32),
            "intrinsics": np.array([intr.fx, intr.fy, intr.cx, intr.cy], np.float64),
            "world_from_camera": view.world_from_camera.astype(np.float64),
            "max_depth": np.float64(view.max_depth),
        }
    else:
        assert observation.clouds is not None
        arrays["counts"] = np.array([len(c) for c in observation.clouds], np.int64)
        arrays["points"] = np.concatenate(
            [np.asarray(c, np.float32).reshape(-1, 3) for c in observation.clouds]
        )
    path = out / OBSERVATION_FILE
    np.savez_compressed(path, **arrays)
    observation.scene_map.save(out / MAP_FILE)
    return path


def load_observation(path: Path | str, map_path: Path | str | None = None) -> Observation:
    """Read `observation.npz` (or a folder holding it) and its map (default `map.json` beside
    it), validated: ObservationError naming the file and the field."""
    path = Path(path)
    npz = path / OBSERVATION_FILE if path.is_dir() else path
    map_file = Path(map_path) if map_path is not None else npz.parent / MAP_FILE
    if not npz.exists():
        raise ObservationError(npz, "not found")
    if not map_file.exists():
        raise ObservationError(map_file, "not found (the map of the fixed parts; pass --map)")
    scene_map = SceneMap.load(map_file)
    try:
        with np.load(npz, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
    except Exception as error:  # any damage of the bytes (zip, zlib, npy header): one line
        raise ObservationError(npz, f"not a readable .npz without pickles: {error}") from None
    try:
        return _from_arrays(arrays, scene_map, str(npz))
    except ValueError as error:
        raise ObservationError(npz, str(error)) from None


CLOUD_FIELDS: Final = ("names", "counts", "points")
RAW_FIELDS: Final = ("names", "depth", "labels", "intrinsics", "world_from_camera", "max_depth")


def _from_arrays(arrays: dict[str, np.ndarray], scene_map: SceneMap, source: str) -> Observation:
    keys = set(arrays)
    form = RAW_FIELDS if "depth" in keys else CLOUD_FIELDS
    missing, unknown = sorted(set(form) - keys), sorted(keys - set(form))
    if missing or unknown:
        raise ValueError(
            f"fields {sorted(keys)}: missing {missing}, unknown {unknown} "
            f"(clouds form: {', '.join(CLOUD_FIELDS)}; raw form: {', '.join(RAW_FIELDS)})"
        )
    names_array = arrays["names"]
    if names_array.ndim != 1 or names_array.dtype.kind != "U":
        raise ValueError(
            f"names: must be (M,) strings, got {names_array.shape} {names_array.dtype}"
        )
    names = tuple(str(n) for n in names_array)
    if form is RAW_FIELDS:
        intrinsics, pose = arrays["intrinsics"], arrays["world_from_camera"]
        max_depth = arrays["max_depth"]
        for key, shape in (("intrinsics", (4,)), ("world_from_camera", (4, 4)), ("max_depth", ())):
            value = arrays[key]
            if value.shape != shape or not np.issubdtype(value.dtype, np.floating):
                raise ValueError(f"{key}: must be {shape} floats, got {value.shape} {value.dtype}")
        h, w = arrays["depth"].shape[:2] if arrays["depth"].ndim >= 2 else (0, 0)
        fx, fy, cx, cy = (float(v) for v in intrinsics)
        view = DepthView(
            arrays["depth"],
            arrays["labels"],
            PinholeIntrinsics(int(w), int(h), fx, fy, cx, cy),
            pose.astype(np.float64),
            float(max_depth),
        )
        return Observation(names, None, view, scene_map, source)
    counts, points = arrays["counts"], arrays["points"]
    if counts.shape != (len(names),) or not np.issubdtype(counts.dtype, np.integer):
        raise ValueError(
            f"counts: must be ({len(names)},) integers, got {counts.shape} {counts.dtype}"
        )
    if counts.size and counts.min() < 0:
        raise ValueError("counts: must not be negative")
    if points.ndim != 2 or points.shape[1:] != (3,) or points.dtype != np.float32:
        raise ValueError(f"points: must be (N, 3) float32, got {points.shape} {points.dtype}")
    if int(counts.sum()) != len(points):
        raise ValueError(f"counts: sum to {int(counts.sum())}, points has {len(points)} rows")
    clouds = tuple(np.split(points, np.cumsum(counts)[:-1])) if len(names) else ()
    return Observation(names, clouds, None, scene_map, source)
