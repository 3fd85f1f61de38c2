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
import re
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, Final

import numpy as np
from scipy.spatial import QhullError

from p2p_tamp.sim.environment import (
    MIN_SIZE,
    EnvironmentSpec,
    check_environment,
    environment_parts,
    finite_number,
    number_list,
    show,
)
from p2p_tamp.sim.geometry import (
    BOWL_WALL,
    MESH_CLASSES,
    OBJECT_CLASSES,
    FclBody,
    Piece,
    body_distance,
    hull_points,
    object_pieces,
    resolve_mesh_path,
)
from p2p_tamp.vocabulary import MAX_OBJECTS

SCENE_VERSION: Final = 1
#: Start-state interpenetration allowed between two bodies (m): resting contact is not overlap.
OVERLAP_TOLERANCE: Final = 0.002
#: Sanity bounds, so that nothing huge or degenerate reaches fcl or PyBullet (either can crash
#: the interpreter on NaN or astronomically large geometry). Objects are graspable things on a
#: 3 m table; |coordinates| stay far below float trouble even for an object that fell off it.
MAX_OBJECT_SIZE: Final = 1.0
WORLD_LIMIT: Final = 100.0
MAX_RESOLUTION: Final = 4096
#: Object names become PDDL object names.
_NAME: Final = re.compile(r"[A-Za-z][A-Za-z0-9_-]*")
_REAL: Final = (int, float, np.integer, np.floating)
_TOP_KEYS: Final = ("version", "name", "environment", "objects", "camera")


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
    def from_dict(cls, data: Any) -> CameraSpec:
        """Inverse of :meth:`to_dict` (missing fields take their defaults); ValueError naming
        the field on malformed input. Ranges are :func:`validate_scene`'s job."""
        if not isinstance(data, dict):
            raise ValueError(f"must be an object, got {show(data)}")
        defaults = {f.name: f.default for f in fields(cls)}
        unknown = sorted(set(data) - set(defaults))
        if unknown:
            raise ValueError(f"unknown keys {unknown}; known: {', '.join(defaults)}")
        kwargs: dict[str, Any] = {}
        for name, value in data.items():
            default = defaults[name]
            if isinstance(default, tuple):
                kwargs[name] = number_list(value, len(default), name)
            elif isinstance(default, int):
                if isinstance(value, bool) or not isinstance(value, int):
                    raise ValueError(f"{name}: must be a whole number, got {show(value)}")
                kwargs[name] = value
            else:
                kwargs[name] = finite_number(value, name)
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
    def from_dict(cls, data: Any) -> SceneObject:
        """Inverse of :meth:`to_dict`; ValueError naming the field on malformed input.

        ``orientation``, ``mesh`` and ``color`` are optional. Ranges are :func:`validate_scene`'s.
        """
        if not isinstance(data, dict):
            raise ValueError(f"must be an object, got {show(data)}")
        known = ("name", "class", "size", "position", "orientation", "mesh", "color")
        unknown = sorted(set(data) - set(known))
        if unknown:
            raise ValueError(f"unknown keys {unknown}; known: {', '.join(known)}")
        missing = [k for k in known[:4] if k not in data]
        if missing:
            raise ValueError(f"missing {', '.join(missing)}")
        return cls(
            name=_text(data["name"], "name"),
            cls=_text(data["class"], "class"),
            size=_vec3(data["size"], "size"),
            position=_vec3(data["position"], "position"),
            orientation=_vec4(data.get("orientation", [0.0, 0.0, 0.0, 1.0]), "orientation"),
            mesh=_text(data.get("mesh", ""), "mesh"),
            color=_vec4(data.get("color", [0.8, 0.3, 0.2, 1.0]), "color"),
        )


def _text(value: Any, what: str) -> str:
    if not isinstance(value, str):
        raise ValueError(f"{what}: must be a string, got {show(value)}")
    return value


def _vec3(value: Any, what: str) -> tuple[float, float, float]:
    x, y, z = number_list(value, 3, what)
    return (x, y, z)


def _vec4(value: Any, what: str) -> tuple[float, float, float, float]:
    x, y, z, w = number_list(value, 4, what)
    return (x, y, z, w)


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
        """Parse and validate JSON text; ``source`` names the file in error messages.

        Every field is checked (type, length, finite, range) before any geometry is built, so
        bad input is a :class:`SceneError`, never a crash inside fcl or PyBullet.
        """
        try:
            data = json.loads(text)
        except (json.JSONDecodeError, RecursionError) as exc:
            raise SceneError(f"{source}: not valid JSON: {exc}") from None
        if not isinstance(data, dict):
            raise SceneError(f"{source}: top level must be an object")
        unknown = sorted(set(data) - set(_TOP_KEYS))
        if unknown:
            raise SceneError(f"{source}: unknown keys {unknown}; known: {', '.join(_TOP_KEYS)}")
        version = data.get("version", SCENE_VERSION)
        if type(version) is not int or version != SCENE_VERSION:
            raise SceneError(f"{source}: unsupported version {show(version)}")
        name = data.get("name", "scene")
        if not isinstance(name, str):
            raise SceneError(f"{source}: name: must be a string, got {show(name)}")
        try:
            env = EnvironmentSpec.from_dict(data.get("environment", {}))
        except ValueError as exc:
            raise SceneError(f"{source}: environment: {exc}") from None
        camera_data = data.get("camera")
        if camera_data is None:
            raise SceneError(f"{source}: camera: missing")
        try:
            camera = CameraSpec.from_dict(camera_data)
        except ValueError as exc:
            raise SceneError(f"{source}: camera: {exc}") from None
        entries = data.get("objects", [])
        if not isinstance(entries, list):
            raise SceneError(f"{source}: objects: must be a list of objects")
        objects = []
        for i, entry in enumerate(entries):
            label = f"objects[{i}]"
            if isinstance(entry, dict) and isinstance(entry.get("name"), str):
                label += f" ({_shown_name(entry['name'])})"
            try:
                objects.append(SceneObject.from_dict(entry))
            except ValueError as exc:
                raise SceneError(f"{source}: {label}: malformed entry: {exc}") from None
        scene = cls(tuple(objects), env, camera, name)
        validate_scene(scene, source, check_overlap=check_overlap)
        return scene


def _shown_name(name: str) -> str:
    return name if _NAME.fullmatch(name) else show(name)


def _label(i: int, obj: SceneObject) -> str:
    name = _shown_name(obj.name) if isinstance(obj.name, str) else show(obj.name)
    return f"objects[{i}] ({name})"


def _finite(values: Any, n: int) -> bool:
    """Whether ``values`` is a sequence of ``n`` finite real numbers."""
    return (
        isinstance(values, tuple | list)
        and len(values) == n
        and all(isinstance(v, _REAL) and not isinstance(v, bool) for v in values)
        and all(math.isfinite(v) for v in values)
    )


def _within(values: tuple[float, ...], low: float, high: float) -> bool:
    return all(low <= v <= high for v in values)


def validate_scene(scene: Scene, source: str = "<scene>", *, check_overlap: bool = True) -> None:
    """Raise :class:`SceneError` naming ``source`` and the entry if the scene is not simulable.

    Checks: a sane camera, a buildable environment (:func:`~p2p_tamp.sim.environment.
    check_environment`), at most MAX_OBJECTS segments; per object a known class, a name
    ``<class>_<suffix>`` usable in PDDL, unique names, finite numbers of the right length, a size
    in [MIN_SIZE, MAX_OBJECT_SIZE] (equal x/y for cylinders and cups, room for a bowl's walls), a
    position within WORLD_LIMIT, a unit quaternion, a colour in [0, 1], a readable OBJ mesh with a
    solid hull; and (``check_overlap``) no two bodies interpenetrating by more than
    :data:`OVERLAP_TOLERANCE` at the start (true geometry, python-fcl). Nothing reaches fcl
    before every number it will see has been checked.
    """
    _check_camera(scene.camera, source)
    try:
        check_environment(scene.environment)
    except ValueError as exc:
        raise SceneError(f"{source}: environment: {exc}") from None
    parts = environment_parts(scene.environment)
    for part in parts:
        if not _solid(part.pieces) or not _finite(part.origin, 3):
            raise SceneError(f"{source}: environment: {part.name} has degenerate geometry")
    n_segments = len(scene.objects) + sum(p.segment for p in parts)
    if n_segments > MAX_OBJECTS:
        raise SceneError(
            f"{source}: objects: {len(scene.objects)} objects + environment segments = "
            f"{n_segments} > MAX_OBJECTS = {MAX_OBJECTS}"
        )
    seen: set[str] = set()
    for i, obj in enumerate(scene.objects):
        where = f"{source}: {_label(i, obj)}"
        _check_object(obj, where)
        if obj.name in seen:
            raise SceneError(f"{where}: duplicate name")
        seen.add(obj.name)
    if check_overlap:
        _check_overlap(scene, source)


def _check_camera(cam: CameraSpec | None, source: str) -> None:
    if cam is None:
        raise SceneError(f"{source}: camera: missing")
    where = f"{source}: camera"
    for name in ("width", "height"):
        value = getattr(cam, name)
        if isinstance(value, bool) or not isinstance(value, int | np.integer):
            raise SceneError(f"{where}: {name} must be a whole number, got {show(value)}")
        if not 1 <= value <= MAX_RESOLUTION:
            raise SceneError(f"{where}: {name} must be in [1, {MAX_RESOLUTION}], got {value}")
    if not _finite((cam.fov_deg, cam.near, cam.far), 3):
        raise SceneError(f"{where}: fov_deg, near and far must be finite numbers")
    for name in ("eye", "target", "up"):
        value = getattr(cam, name)
        if not _finite(value, 3) or not _within(value, -WORLD_LIMIT, WORLD_LIMIT):
            raise SceneError(
                f"{where}: {name} must be 3 numbers within ±{WORLD_LIMIT:g} m, got {show(value)}"
            )
    if not 0 < cam.near < cam.far <= WORLD_LIMIT:
        raise SceneError(
            f"{where}: need 0 < near < far <= {WORLD_LIMIT:g}, got near {cam.near}, far {cam.far}"
        )
    if not 1 <= cam.fov_deg <= 179:
        raise SceneError(f"{where}: fov_deg must be in [1, 179], got {cam.fov_deg}")
    forward = np.subtract(cam.target, cam.eye, dtype=np.float64)
    distance = float(np.linalg.norm(forward))
    if distance < MIN_SIZE:
        raise SceneError(f"{where}: eye and target must be at least {MIN_SIZE} m apart")
    up = np.asarray(cam.up, dtype=np.float64)
    up_norm = float(np.linalg.norm(up))
    if up_norm < 1e-6 or np.linalg.norm(np.cross(forward / distance, up / up_norm)) < 1e-6:
        raise SceneError(f"{where}: up must be a non-zero vector not parallel to target − eye")


def _check_object(obj: SceneObject, where: str) -> None:
    """Everything about one object except its name's uniqueness and overlaps."""
    if not isinstance(obj.cls, str) or obj.cls not in OBJECT_CLASSES:
        raise SceneError(
            f"{where}: unknown object class {show(obj.cls)}; known: {', '.join(OBJECT_CLASSES)}"
        )
    if not isinstance(obj.name, str) or not obj.name.startswith(obj.cls + "_"):
        raise SceneError(f"{where}: name must start with its class, e.g. {obj.cls}_1")
    if not _NAME.fullmatch(obj.name):
        raise SceneError(f"{where}: name may hold only letters, digits, '_' and '-'")
    if not _finite(obj.size, 3) or not _within(obj.size, MIN_SIZE, MAX_OBJECT_SIZE):
        raise SceneError(
            f"{where}: size must be positive (at least {MIN_SIZE} m, at most "
            f"{MAX_OBJECT_SIZE:g} m), got {show(obj.size, 60)}"
        )
    sx, sy, sz = obj.size
    if obj.cls in ("cylinder", "cup") and not math.isclose(sx, sy):
        raise SceneError(f"{where}: size x and y (the diameter) must be equal")
    if obj.cls == "bowl" and (min(sx, sy) <= 2 * BOWL_WALL or sz <= BOWL_WALL):
        raise SceneError(f"{where}: a bowl needs room for its {BOWL_WALL} m walls and floor")
    if not _finite(obj.position, 3) or not _within(obj.position, -WORLD_LIMIT, WORLD_LIMIT):
        raise SceneError(f"{where}: position must be 3 finite numbers within ±{WORLD_LIMIT:g} m")
    # The bound first: a huge component would overflow the norm.
    quat_ok = _finite(obj.orientation, 4) and _within(obj.orientation, -2.0, 2.0)
    if not quat_ok or not math.isclose(float(np.linalg.norm(obj.orientation)), 1.0, abs_tol=1e-3):
        raise SceneError(f"{where}: orientation must be a unit quaternion (x, y, z, w)")
    if not _finite(obj.color, 4) or not _within(obj.color, 0.0, 1.0):
        raise SceneError(f"{where}: color must be 4 numbers (r, g, b, a) in [0, 1]")
    if not isinstance(obj.mesh, str):
        raise SceneError(f"{where}: mesh must be a string, got {show(obj.mesh)}")
    if obj.cls != "mesh" and obj.mesh:
        raise SceneError(f"{where}: class {obj.cls} takes no mesh file; leave 'mesh' empty")
    is_obj = obj.mesh.lower().endswith(".obj")
    if obj.cls == "mesh" and not (is_obj and resolve_mesh_path(obj.mesh).is_file()):
        raise SceneError(f"{where}: mesh file {show(obj.mesh, 120)} not found (an .obj file)")
    try:
        pieces = object_pieces(obj.cls, obj.size, obj.mesh)
        if obj.cls in MESH_CLASSES:
            hull_points(pieces)  # builds the mesh's hull as fcl will (cached); a flat one fails
    except (OSError, ValueError, QhullError) as exc:
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise SceneError(
            f"{where}: mesh {show(obj.mesh, 120)} unusable: {show(reason, 120)}"
        ) from None
    if not _solid(pieces):
        raise SceneError(f"{where}: degenerate geometry")


def _solid(pieces: tuple[Piece, ...]) -> bool:
    """Whether every piece has finite positive dimensions and a finite placement."""
    return all(
        _finite(p.dims, len(p.dims))
        and all(d > 0 for d in p.dims)
        and _finite(p.offset, 3)
        and _finite(p.quat, 4)
        for p in pieces
    )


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
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(f"{path}: cannot read: {exc}") from None
    return Scene.from_json(text, str(path), check_overlap=check_overlap)


def save_scene(scene: Scene, path: str | Path) -> None:
    """Validate ``scene`` (without the overlap test) and write it as JSON to ``path``."""
    validate_scene(scene, str(path), check_overlap=False)
    Path(path).write_text(scene.to_json() + "\n")
