"""Scene description: objects (class, size, pose), environment and camera, as JSON.

A scene file fully determines a simulated world: :class:`~p2p_tamp.sim.world.World` rebuilds it
exactly. Poses are world frame, metres; quaternions (x, y, z, w); an object's position is the
centre of its bounding box (see :mod:`p2p_tamp.sim.geometry`).

File format (``version`` 1)::

    {"version": 1, "name": "...",
     "environment": {"cupboard": {...} | null, "cabinet": {...} | null, "bin": {...} | null,
                     "table_segment": true},
     "objects": [{"name": "cup_1", "class": "cup", "size": [x, y, z],
                  "position": [x, y, z], "orientation": [qx, qy, qz, qw], "mesh": ""}],
     "camera": {"eye": [...], "target": [...], "up": [0, 0, 1], "width": 256, "height": 256,
                "fov_deg": 50.0, "near": 0.05, "far": 5.0}}
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Final

import numpy as np

from p2p_tamp.sim.environment import EnvironmentSpec, environment_parts
from p2p_tamp.sim.geometry import (
    MESH_CLASSES,
    OBJECT_CLASSES,
    FclBody,
    body_distance,
    object_pieces,
    resolve_mesh_path,
)
from p2p_tamp.vocabulary import MAX_OBJECTS

SCENE_VERSION: Final = 1
#: Start-state interpenetration allowed between two bodies (m): resting contact is not overlap.
OVERLAP_TOLERANCE: Final = 0.002


class SceneError(ValueError):
    """A scene file or Scene that cannot be simulated; the message names the offending entry."""


@dataclass(frozen=True)
class CameraSpec:
    """A pinhole camera looking from ``eye`` at ``target`` (world frame, metres).

    ``fov_deg`` is the vertical field of view; ``width``/``height`` in pixels; ``near``/``far``
    clip planes (m). Pixels are square, the principal point is the image centre.
    """

    eye: tuple[float, float, float] = (0.0, -1.1, 0.75)
    target: tuple[float, float, float] = (0.0, 0.0, 0.35)
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    width: int = 256
    height: int = 256
    fov_deg: float = 50.0
    near: float = 0.05
    far: float = 5.0

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in vars(self).items()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> CameraSpec:
        """Inverse of :meth:`to_dict`."""
        kwargs: dict[str, Any] = {
            k: tuple(float(x) for x in v) if isinstance(v, list) else v for k, v in data.items()
        }
        return cls(**kwargs)


@dataclass(frozen=True)
class SceneObject:
    """A movable object. ``size`` is its bounding box (x, y, z) in its own frame (m).

    ``cls`` is one of :data:`~p2p_tamp.sim.geometry.OBJECT_CLASSES`; ``mesh`` (class ``mesh`` only)
    is an OBJ path relative to pybullet_data (e.g. ``random_urdfs/000/000.obj``) or absolute.
    """

    name: str
    cls: str
    size: tuple[float, float, float]
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    mesh: str = ""
    color: tuple[float, float, float, float] = (0.8, 0.3, 0.2, 1.0)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary (``cls`` is written as ``class``)."""
        return {
            "name": self.name,
            "class": self.cls,
            "size": list(self.size),
            "position": list(self.position),
            "orientation": list(self.orientation),
            "mesh": self.mesh,
            "color": list(self.color),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SceneObject:
        """Inverse of :meth:`to_dict`."""
        return cls(
            name=str(data["name"]),
            cls=str(data["class"]),
            size=_vec(data["size"], 3),
            position=_vec(data["position"], 3),
            orientation=_vec(data.get("orientation", [0, 0, 0, 1]), 4),
            mesh=str(data.get("mesh", "")),
            color=_vec(data.get("color", [0.8, 0.3, 0.2, 1.0]), 4),
        )


def _vec(value: Any, n: int) -> Any:
    out = tuple(float(v) for v in value)
    if len(out) != n:
        raise ValueError(f"expected {n} numbers, got {len(out)}")
    return out


@dataclass(frozen=True)
class Scene:
    """A complete scene: environment, movable objects (in slot order) and the camera."""

    objects: tuple[SceneObject, ...]
    environment: EnvironmentSpec = field(default_factory=EnvironmentSpec)
    camera: CameraSpec | None = field(default_factory=CameraSpec)
    name: str = "scene"

    def object(self, name: str) -> SceneObject:
        """The object called ``name``; KeyError listing the known names otherwise."""
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise KeyError(f"no object {name!r}; objects: {', '.join(o.name for o in self.objects)}")

    def with_object(self, obj: SceneObject) -> Scene:
        """A copy with the object of the same name replaced by ``obj``."""
        objs = tuple(obj if o.name == obj.name else o for o in self.objects)
        return replace(self, objects=objs)

    def to_json(self) -> str:
        """The scene as JSON text (format in the module docstring)."""
        data = {
            "version": SCENE_VERSION,
            "name": self.name,
            "environment": self.environment.to_dict(),
            "objects": [o.to_dict() for o in self.objects],
            "camera": None if self.camera is None else self.camera.to_dict(),
        }
        return json.dumps(data, indent=1)

    @classmethod
    def from_json(cls, text: str, source: str = "<string>", *, check_overlap: bool = True) -> Scene:
        """Parse and validate JSON text; ``source`` names the file in error messages."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise SceneError(f"{source}: not valid JSON: {exc}") from None
        if not isinstance(data, dict):
            raise SceneError(f"{source}: top level must be an object")
        if data.get("version", SCENE_VERSION) != SCENE_VERSION:
            raise SceneError(f"{source}: unsupported version {data.get('version')!r}")
        try:
            env = EnvironmentSpec.from_dict(data.get("environment") or {})
        except (KeyError, TypeError, ValueError) as exc:
            raise SceneError(f"{source}: environment: {exc}") from None
        camera_data = data.get("camera")
        if camera_data is None:
            raise SceneError(f"{source}: camera: missing")
        try:
            camera = CameraSpec.from_dict(camera_data)
        except (KeyError, TypeError, ValueError) as exc:
            raise SceneError(f"{source}: camera: {exc}") from None
        entries = data.get("objects", [])
        if not isinstance(entries, list):
            raise SceneError(f"{source}: objects: must be a list of objects")
        objects = []
        for i, entry in enumerate(entries):
            label = f"objects[{i}]"
            if isinstance(entry, dict) and "name" in entry:
                label += f" ({entry['name']})"
            try:
                objects.append(SceneObject.from_dict(entry))
            except (KeyError, TypeError, ValueError) as exc:
                raise SceneError(f"{source}: {label}: malformed entry: {exc}") from None
        scene = cls(tuple(objects), env, camera, str(data.get("name", "scene")))
        validate_scene(scene, source, check_overlap=check_overlap)
        return scene


def _label(i: int, obj: SceneObject) -> str:
    return f"objects[{i}] ({obj.name})"


def validate_scene(scene: Scene, source: str = "<scene>", *, check_overlap: bool = True) -> None:
    """Raise :class:`SceneError` naming ``source`` and the entry if the scene is not simulable.

    Checks: known class, name ``<class>_<suffix>``, unique names, positive finite size, equal x/y
    for cylinders and cups, a readable mesh, a unit quaternion, a camera, at most MAX_OBJECTS
    segments, and (``check_overlap``) no two bodies interpenetrating by more than
    :data:`OVERLAP_TOLERANCE` at the start (true geometry, python-fcl).
    """
    if scene.camera is None:
        raise SceneError(f"{source}: camera: missing")
    cam = scene.camera
    numbers = (
        cam.width,
        cam.height,
        cam.fov_deg,
        cam.near,
        cam.far,
        *cam.eye,
        *cam.target,
        *cam.up,
    )
    if not all(isinstance(v, int | float) and math.isfinite(v) for v in numbers):
        raise SceneError(f"{source}: camera: every field must be a finite number")
    if cam.width <= 0 or cam.height <= 0:
        raise SceneError(f"{source}: camera: resolution must be positive")
    if not 0 < cam.near < cam.far:
        raise SceneError(
            f"{source}: camera: need 0 < near < far, got near {cam.near}, far {cam.far}"
        )
    if not 0 < cam.fov_deg < 180:
        raise SceneError(f"{source}: camera: fov_deg must be in (0, 180), got {cam.fov_deg}")
    seen: set[str] = set()
    for i, obj in enumerate(scene.objects):
        where = f"{source}: {_label(i, obj)}"
        if obj.cls not in OBJECT_CLASSES:
            raise SceneError(
                f"{where}: unknown object class {obj.cls!r}; known: {', '.join(OBJECT_CLASSES)}"
            )
        if not obj.name.startswith(obj.cls + "_"):
            raise SceneError(f"{where}: name must start with its class, e.g. {obj.cls}_1")
        if obj.name in seen:
            raise SceneError(f"{where}: duplicate name")
        seen.add(obj.name)
        if not all(math.isfinite(s) and s > 0 for s in obj.size):
            raise SceneError(f"{where}: size must be positive, got {list(obj.size)}")
        if obj.cls in ("cylinder", "cup") and not math.isclose(obj.size[0], obj.size[1]):
            raise SceneError(f"{where}: size x and y (the diameter) must be equal")
        if not all(math.isfinite(v) for v in obj.position):
            raise SceneError(f"{where}: position must be finite")
        if not math.isclose(float(np.linalg.norm(obj.orientation)), 1.0, abs_tol=1e-3):
            raise SceneError(f"{where}: orientation must be a unit quaternion (x, y, z, w)")
        if obj.cls == "mesh" and not resolve_mesh_path(obj.mesh).is_file():
            raise SceneError(f"{where}: mesh file {obj.mesh!r} not found")
        if obj.cls in MESH_CLASSES and obj.cls != "mesh" and obj.mesh:
            raise SceneError(f"{where}: class {obj.cls} has a fixed mesh; leave 'mesh' empty")
    parts = environment_parts(scene.environment)
    n_segments = len(scene.objects) + sum(p.segment for p in parts)
    if n_segments > MAX_OBJECTS:
        raise SceneError(
            f"{source}: objects: {len(scene.objects)} objects + environment segments = "
            f"{n_segments} > MAX_OBJECTS = {MAX_OBJECTS}"
        )
    if check_overlap:
        _check_overlap(scene, source)


def _check_overlap(scene: Scene, source: str) -> None:
    env = [
        (p.name, FclBody.build(p.pieces), p.origin) for p in environment_parts(scene.environment)
    ]
    for _, body, origin in env:
        body.set_pose(np.asarray(origin), np.array([0.0, 0.0, 0.0, 1.0]))
    cab = scene.environment.cabinet
    if cab is not None:
        for name, body, origin in env:
            if name.startswith("drawer"):
                moved = np.asarray(origin) - np.array([0.0, cab.opening, 0.0])
                body.set_pose(moved, np.array([0.0, 0.0, 0.0, 1.0]))
    bodies = []
    for obj in scene.objects:
        body = FclBody.build(object_pieces(obj.cls, obj.size, obj.mesh))
        body.set_pose(np.asarray(obj.position), np.asarray(obj.orientation))
        bodies.append(body)
    for i, (obj, body) in enumerate(zip(scene.objects, bodies, strict=True)):
        for name, env_body, _ in env:
            if body_distance(body, env_body) < -OVERLAP_TOLERANCE:
                raise SceneError(f"{source}: {_label(i, obj)}: overlaps {name} at the start")
        for j in range(i):
            if body_distance(body, bodies[j]) < -OVERLAP_TOLERANCE:
                other = scene.objects[j].name
                raise SceneError(f"{source}: {_label(i, obj)}: overlaps {other} at the start")


def load_scene(path: str | Path, *, check_overlap: bool = True) -> Scene:
    """Read and validate a scene file; :class:`SceneError` names the file and the entry."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise SceneError(f"{path}: cannot read: {exc}") from None
    return Scene.from_json(text, str(path), check_overlap=check_overlap)


def save_scene(scene: Scene, path: str | Path) -> None:
    """Validate ``scene`` (without the overlap test) and write it as JSON to ``path``."""
    validate_scene(scene, str(path), check_overlap=False)
    Path(path).write_text(scene.to_json() + "\n")
