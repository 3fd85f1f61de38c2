"""A PyBullet world built from a :class:`~p2p_tamp.sim.scene.Scene`: primitives, rendering,
ground-truth predicates and PDDL facts.

Each :class:`World` owns one PyBullet DIRECT client and passes its id to every call, so worker
processes can each run their own world. Bodies are built once; :meth:`World.reset` to a scene
with the same objects and environment only resets poses and the drawer joint.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path
from types import TracebackType
from typing import Final

import numpy as np

from p2p_tamp.perception.camera import PinholeIntrinsics
from p2p_tamp.perception.clouds import SceneClouds, segment_clouds
from p2p_tamp.sim import camera as cam
from p2p_tamp.sim.bullet import p
from p2p_tamp.sim.environment import (
    BIN,
    DRAWER,
    SHELF_HIGH,
    SHELF_LOW,
    TABLE,
    EnvPart,
    cabinet_urdf,
    environment_parts,
)
from p2p_tamp.sim.geometry import (
    CONTAINER_CLASSES,
    FclBody,
    Piece,
    body_distance,
    container_floor,
    hull_aabbs,
    hull_points,
    object_pieces,
    quat_to_matrix,
    resolve_mesh_path,
)
from p2p_tamp.sim.predicates import CONTACT_DISTANCE, Relations, compute_relations, pddl_facts
from p2p_tamp.sim.scene import CameraSpec, Scene, SceneObject, validate_scene
from p2p_tamp.vocabulary import PRIMITIVE_PARAMETERS, PRIMITIVES

#: Physics step (s) and the number of steps a primitive settles for (0.125 s by default): long
#: enough for a 2 mm drop to land and for an unsupported object to visibly start falling.
TIME_STEP: Final = 1.0 / 240.0
SETTLE_STEPS: Final = 30
#: Height above the support at which pick-and-place releases an object (m).
PLACE_CLEARANCE: Final = 0.002
#: Settling outcome thresholds: an object "fell" if it dropped more than FALL_DROP (m) or tilted
#: more than FALL_TILT_DEG; another object was "disturbed" if it moved more than DISTURB_DISTANCE
#: (m); a placement "interpenetrates" if bodies overlap by more than PENETRATION_TOLERANCE (m).
FALL_DROP: Final = 0.02
FALL_TILT_DEG: Final = 20.0
DISTURB_DISTANCE: Final = 0.01
PENETRATION_TOLERANCE: Final = 0.005
#: Object mass (kg) and friction coefficient.
OBJECT_MASS: Final = 0.2
FRICTION: Final = 0.8

_IDENTITY_QUAT = np.array([0.0, 0.0, 0.0, 1.0])


@dataclass(frozen=True)
class Action:
    """A primitive with its arguments: ``obj`` is moved (or the drawer opened/closed), ``target``
    the surface / bin (the drawer itself for open/close), ``params`` as PRIMITIVE_PARAMETERS says
    (world frame, metres)."""

    primitive: str
    obj: str
    target: str
    params: tuple[float, ...]


@dataclass(frozen=True)
class PrimitiveResult:
    """What a primitive did.

    moved: objects the primitive itself moved (the object, its contents, the drawer's contents);
    commanded / achieved: (x, y, z) of the manipulated object after the teleport and after
    settling; penetration: deepest overlap (m) between bodies right after the teleport;
    fell: objects that dropped or tipped while settling; disturbed: objects other than ``moved``
    that moved while settling; stable: nothing fell and no overlap beyond the tolerance.
    """

    action: Action
    moved: tuple[str, ...]
    commanded: tuple[float, float, float]
    achieved: tuple[float, float, float]
    penetration: float
    fell: tuple[str, ...]
    disturbed: tuple[str, ...]
    stable: bool


@dataclass(frozen=True, eq=False)
class Observation:
    """A rendered view: rgb (H, W, 3) uint8; depth (H, W) float32 z-depth (m); seg (H, W) int32,
    index into ``names`` or −1 (background and non-segment structure); the camera's intrinsics
    and (4, 4) world_from_camera (OpenCV axes)."""

    names: tuple[str, ...]
    rgb: np.ndarray
    depth: np.ndarray
    seg: np.ndarray
    intrinsics: PinholeIntrinsics
    world_from_camera: np.ndarray


@dataclass(eq=False)
class _Part:
    """A body (or the drawer link) the world tracks; mutable pose mirror of the simulator."""

    name: str
    cls: str
    movable: bool
    segment: bool
    body: int
    link: int
    fcl: FclBody
    support: float
    position: np.ndarray
    quat: np.ndarray
    hull: np.ndarray  # (P, 3) body-frame hull points: exact world AABBs at any pose


def _signature(scene: Scene) -> tuple[object, ...]:
    """What must match for :meth:`World.reset` to reuse the bodies."""
    env = scene.environment
    cab = None if env.cabinet is None else replace(env.cabinet, opening=0.0)
    objs = tuple((o.name, o.cls, o.size, o.mesh, o.color) for o in scene.objects)
    return (objs, env.cupboard, cab, env.bin, env.table_segment)


class World:
    """A simulated scene in its own PyBullet DIRECT client.

    ``object_names``: movable objects in scene order, then environment segments (shelf_low,
    shelf_high, drawer_1, table, those present). All arrays returned follow that order.
    """

    def __init__(self, scene: Scene, *, settle_steps: int = SETTLE_STEPS, validate: bool = True):
        if validate:
            validate_scene(scene, scene.name)
        self.settle_steps = settle_steps
        self._client = p.connect(p.DIRECT)
        self._tmp = tempfile.TemporaryDirectory(prefix="p2p_world_")
        self._shapes: dict[tuple[object, ...], tuple[int, int]] = {}
        self._parts: list[_Part] = []
        self._signature: tuple[object, ...] = ()
        self._build(scene)

    # ----------------------------------------------------------------- lifecycle
    def close(self) -> None:
        """Disconnect the client and delete the generated URDF; idempotent."""
        if self._client >= 0:
            p.disconnect(physicsClientId=self._client)
            self._client = -1
            self._tmp.cleanup()

    def __enter__(self) -> World:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    @property
    def client(self) -> int:
        """The PyBullet client id this world owns."""
        return self._client

    def reset(self, scene: Scene, *, validate: bool = True) -> None:
        """Put the world in ``scene``: reuse bodies when only poses / drawer opening differ."""
        if validate:
            validate_scene(scene, scene.name)
        if _signature(scene) != self._signature:
            p.resetSimulation(physicsClientId=self._client)
            self._shapes.clear()
            self._build(scene)
            return
        for obj in scene.objects:
            part = self._part(obj.name)
            self._set_object_pose(part, np.asarray(obj.position), np.asarray(obj.orientation))
        if scene.environment.cabinet is not None:
            self._set_drawer(scene.environment.cabinet.opening)
        self._scene = scene

    # ----------------------------------------------------------------- building
    def _build(self, scene: Scene) -> None:
        c = self._client
        p.setGravity(0.0, 0.0, -9.81, physicsClientId=c)
        p.setTimeStep(TIME_STEP, physicsClientId=c)
        p.setPhysicsEngineParameter(numSolverIterations=20, physicsClientId=c)
        self._scene = scene
        self._signature = _signature(scene)
        self._parts = []
        self._drawer_joint: tuple[int, float, float] | None = None  # body, max, opening
        for obj in scene.objects:
            self._parts.append(self._build_object(obj))
        for env_part in environment_parts(scene.environment):
            if env_part.cls == "cabinet":
                continue  # one URDF body with the drawer, built at the drawer's (segment) slot
            if env_part.name == DRAWER:
                self._parts.extend(self._build_cabinet(scene))
            else:
                self._parts.append(self._build_static(env_part))
        self._index = {part.name: i for i, part in enumerate(self._parts)}
        self._segments = tuple(i for i, part in enumerate(self._parts) if part.segment)
        # Predicates cover the segments plus the named non-segment targets (bin, a hidden table).
        self._fact_parts = tuple(
            i for i, part in enumerate(self._parts) if part.segment or part.name in (BIN, TABLE)
        )
        max_body = max(part.body for part in self._parts)
        self._seg_lut = np.full((max_body + 1, 2), -1, dtype=np.int32)
        for slot, i in enumerate(self._segments):
            part = self._parts[i]
            self._seg_lut[part.body, part.link + 1] = slot
        if scene.environment.cabinet is not None:
            self._set_drawer(scene.environment.cabinet.opening)

    def _shape(self, key: tuple[object, ...], pieces: tuple[Piece, ...]) -> tuple[int, int]:
        if key in self._shapes:
            return self._shapes[key]
        c = self._client
        if pieces[0].kind in ("cylinder", "mesh"):  # single-piece shapes
            piece = pieces[0]
            if piece.kind == "cylinder":
                r, h = piece.dims
                col = p.createCollisionShape(p.GEOM_CYLINDER, radius=r, height=h, physicsClientId=c)
                vis = p.createVisualShape(p.GEOM_CYLINDER, radius=r, length=h, physicsClientId=c)
            else:
                kwargs = {
                    "fileName": str(resolve_mesh_path(piece.mesh_file)),
                    "meshScale": list(piece.dims),
                }
                col = p.createCollisionShape(
                    p.GEOM_MESH, collisionFramePosition=piece.offset, physicsClientId=c, **kwargs
                )
                vis = p.createVisualShape(
                    p.GEOM_MESH, visualFramePosition=piece.offset, physicsClientId=c, **kwargs
                )
        else:
            n = len(pieces)
            half = [list(pc.dims) for pc in pieces]
            pos = [list(pc.offset) for pc in pieces]
            orn = [list(pc.quat) for pc in pieces]
            col = p.createCollisionShapeArray(
                shapeTypes=[p.GEOM_BOX] * n,
                halfExtents=half,
                collisionFramePositions=pos,
                collisionFrameOrientations=orn,
                physicsClientId=c,
            )
            vis = p.createVisualShapeArray(
                shapeTypes=[p.GEOM_BOX] * n,
                halfExtents=half,
                visualFramePositions=pos,
                visualFrameOrientations=orn,
                physicsClientId=c,
            )
        self._shapes[key] = (col, vis)
        return col, vis

    def _build_object(self, obj: SceneObject) -> _Part:
        pieces = object_pieces(obj.cls, obj.size, obj.mesh)
        col, vis = self._shape((obj.cls, obj.size, obj.mesh), pieces)
        body = p.createMultiBody(
            baseMass=OBJECT_MASS,
            baseCollisionShapeIndex=col,
            baseVisualShapeIndex=vis,
            basePosition=obj.position,
            baseOrientation=obj.orientation,
            physicsClientId=self._client,
        )
        p.changeVisualShape(body, -1, rgbaColor=obj.color, physicsClientId=self._client)
        p.changeDynamics(body, -1, lateralFriction=FRICTION, physicsClientId=self._client)
        part = _Part(
            obj.name,
            obj.cls,
            True,
            True,
            body,
            -1,
            FclBody.build(pieces),
            container_floor(obj.cls),
            np.asarray(obj.position, dtype=np.float64),
            np.asarray(obj.orientation, dtype=np.float64),
            hull_points(pieces),
        )
        part.fcl.set_pose(part.position, part.quat)
        return part

    def _build_static(self, env_part: EnvPart) -> _Part:
        col, vis = self._shape(("env", env_part.name, env_part.pieces), env_part.pieces)
        body = p.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=col,
            baseVisualShapeIndex=vis,
            basePosition=env_part.origin,
            physicsClientId=self._client,
        )
        color = {"shelf": (0.85, 0.8, 0.7, 1), "table": (0.5, 0.5, 0.55, 1)}.get(
            env_part.cls, (0.65, 0.6, 0.5, 1)
        )
        p.changeVisualShape(body, -1, rgbaColor=color, physicsClientId=self._client)
        p.changeDynamics(body, -1, lateralFriction=FRICTION, physicsClientId=self._client)
        return self._env_record(env_part, body, -1)

    def _env_record(self, env_part: EnvPart, body: int, link: int) -> _Part:
        part = _Part(
            env_part.name,
            env_part.cls,
            False,
            env_part.segment,
            body,
            link,
            FclBody.build(env_part.pieces),
            env_part.support,
            np.asarray(env_part.origin, dtype=np.float64),
            _IDENTITY_QUAT.copy(),
            hull_points(env_part.pieces),
        )
        part.fcl.set_pose(part.position, part.quat)
        return part

    def _build_cabinet(self, scene: Scene) -> list[_Part]:
        spec = scene.environment.cabinet
        assert spec is not None
        parts = {e.name: e for e in environment_parts(scene.environment)}
        cabinet, drawer = parts["cabinet_1"], parts[DRAWER]
        path = Path(self._tmp.name) / f"cabinet_{len(self._shapes)}.urdf"
        path.write_text(cabinet_urdf(spec))
        body = p.loadURDF(
            str(path), cabinet.origin, useFixedBase=True, physicsClientId=self._client
        )
        p.changeDynamics(body, 0, lateralFriction=FRICTION, physicsClientId=self._client)
        self._drawer_closed = np.asarray(drawer.origin, dtype=np.float64)
        self._drawer_joint = (body, spec.max_opening, 0.0)
        return [self._env_record(cabinet, body, -1), self._env_record(drawer, body, 0)]

    # ----------------------------------------------------------------- state access
    @property
    def scene(self) -> Scene:
        """The current state as a Scene (object poses and drawer opening as simulated now)."""
        objs = []
        for obj in self._scene.objects:
            part = self._part(obj.name)
            x, y, z = (float(v) for v in part.position)
            qx, qy, qz, qw = (float(v) for v in part.quat)
            objs.append(replace(obj, position=(x, y, z), orientation=(qx, qy, qz, qw)))
        env = self._scene.environment
        if env.cabinet is not None:
            env = replace(env, cabinet=replace(env.cabinet, opening=self.drawer_opening))
        return replace(self._scene, objects=tuple(objs), environment=env)

    @property
    def object_names(self) -> tuple[str, ...]:
        """Names of the M segments: movable objects, then environment segments."""
        return tuple(self._parts[i].name for i in self._segments)

    @property
    def movable_names(self) -> tuple[str, ...]:
        """Names of the movable objects, in scene order."""
        return tuple(part.name for part in self._parts if part.movable)

    @property
    def drawer_opening(self) -> float:
        """Current drawer joint position (m); 0 without a drawer."""
        return 0.0 if self._drawer_joint is None else self._drawer_joint[2]

    def _part(self, name: str) -> _Part:
        try:
            return self._parts[self._index[name]]
        except KeyError:
            known = ", ".join(part.name for part in self._parts)
            raise KeyError(f"no object {name!r} in the world; known: {known}") from None

    def poses(self) -> np.ndarray:
        """(M, 7) float64 [x, y, z, qx, qy, qz, qw] of the segments, world frame."""
        return np.stack(
            [np.concatenate([self._parts[i].position, self._parts[i].quat]) for i in self._segments]
        )

    def aabbs(self, names: tuple[str, ...] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Exact world AABBs (lower (N, 3), upper (N, 3)) of ``names`` (default: the segments)."""
        idx = self._segments if names is None else tuple(self._index[n] for n in names)
        return self._aabbs(idx)

    def _aabbs(self, idx: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
        parts = [self._parts[i] for i in idx]
        return hull_aabbs(
            [pt.hull for pt in parts],
            np.stack([pt.position for pt in parts]),
            np.stack([pt.quat for pt in parts]),
        )

    def _sync(self) -> None:
        """Read movable poses back from the simulator into the mirrors and fcl objects."""
        for part in self._parts:
            if part.movable:
                pos, quat = p.getBasePositionAndOrientation(part.body, physicsClientId=self._client)
                part.position = np.asarray(pos, dtype=np.float64)
                part.quat = np.asarray(quat, dtype=np.float64)
                part.fcl.set_pose(part.position, part.quat)

    def _set_object_pose(self, part: _Part, position: np.ndarray, quat: np.ndarray) -> None:
        c = self._client
        p.resetBasePositionAndOrientation(
            part.body, position.tolist(), quat.tolist(), physicsClientId=c
        )
        p.resetBaseVelocity(part.body, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], physicsClientId=c)
        part.position = np.asarray(position, dtype=np.float64)
        part.quat = np.asarray(quat, dtype=np.float64)
        part.fcl.set_pose(part.position, part.quat)

    def _set_drawer(self, opening: float) -> None:
        assert self._drawer_joint is not None
        body, max_opening, _ = self._drawer_joint
        q = float(np.clip(opening, 0.0, max_opening))
        c = self._client
        p.resetJointState(body, 0, q, 0.0, physicsClientId=c)
        # Hold the drawer where it was put while the scene settles.
        p.setJointMotorControl2(
            body, 0, p.POSITION_CONTROL, targetPosition=q, force=500.0, physicsClientId=c
        )
        self._drawer_joint = (body, max_opening, q)
        drawer = self._part(DRAWER)
        drawer.position = self._drawer_closed - np.array([0.0, q, 0.0])
        drawer.fcl.set_pose(drawer.position, drawer.quat)

    # ----------------------------------------------------------------- geometry queries
    def _distances(self, idx: tuple[int, ...]) -> np.ndarray:
        """(N, N) signed distances between parts ``idx`` (m); +inf where not evaluated.

        Only pairs with a movable member whose AABBs come within CONTACT_DISTANCE are sent to fcl;
        static–static pairs never touch in the simulator either.
        """
        parts = [self._parts[i] for i in idx]
        lower, upper = self._aabbs(idx)
        movable = np.array([pt.movable for pt in parts])
        near = np.all(
            (lower[:, None] <= upper[None] + CONTACT_DISTANCE)
            & (lower[None] <= upper[:, None] + CONTACT_DISTANCE),
            axis=-1,
        )
        near &= movable[:, None] | movable[None, :]
        out = np.full((len(idx), len(idx)), np.inf)
        for a, b in zip(*np.nonzero(np.triu(near, 1)), strict=True):
            out[a, b] = out[b, a] = body_distance(parts[a].fcl, parts[b].fcl)
        return out

    def _relations(self, idx: tuple[int, ...]) -> Relations:
        parts = [self._parts[i] for i in idx]
        lower, upper = self.aabbs(tuple(pt.name for pt in parts))
        contact = self._distances(idx) <= CONTACT_DISTANCE
        names = tuple(pt.name for pt in parts)
        is_drawer = np.array([pt.cls == "drawer" for pt in parts])
        opening = np.where(is_drawer, self.drawer_opening, 0.0)
        return compute_relations(
            names,
            lower,
            upper,
            contact,
            np.array([pt.movable for pt in parts]),
            is_drawer,
            opening,
            names.index(SHELF_LOW) if SHELF_LOW in names else None,
            names.index(SHELF_HIGH) if SHELF_HIGH in names else None,
        )

    def ground_truth(self) -> Relations:
        """Predicates over :attr:`object_names` (see :mod:`p2p_tamp.sim.predicates`)."""
        return self._relations(self._fact_parts).subset(self.object_names)

    def pddl_facts(self) -> list[tuple[str, tuple[str, ...]]]:
        """PDDL facts (on, inside, blocking, opened, closed) over the segments plus the bin and
        table, as ``(predicate, args)`` tuples; ``("blocking", (a, b))`` means a blocks b."""
        return pddl_facts(self._relations(self._fact_parts))

    # ----------------------------------------------------------------- rendering
    def render(self, camera: CameraSpec | None = None) -> Observation:
        """Render ``camera`` (default: the scene's camera); seg indexes :attr:`object_names`."""
        spec = camera if camera is not None else self._scene.camera
        if spec is None:
            raise ValueError("no camera given and the scene has none")
        raw = cam.render(self._client, spec)
        seg = np.full(raw.body.shape, -1, dtype=np.int32)
        hit = (raw.body >= 0) & (raw.body < len(self._seg_lut)) & (raw.link <= 0)
        seg[hit] = self._seg_lut[raw.body[hit], raw.link[hit] + 1]
        return Observation(
            self.object_names,
            raw.rgb,
            raw.depth,
            seg,
            cam.intrinsics(spec),
            cam.world_from_camera(spec),
        )

    def observe(
        self,
        rng: np.random.Generator,
        camera: CameraSpec | None = None,
        *,
        mask_kernel: int = 0,
        depth_noise_std: float = 0.0,
        on_empty: str = "raise",
    ) -> SceneClouds:
        """Render and segment: per-object clouds (M, 128, 3) float32, world frame."""
        return self.clouds(
            self.render(camera),
            rng,
            camera,
            mask_kernel=mask_kernel,
            depth_noise_std=depth_noise_std,
            on_empty=on_empty,
        )

    def clouds(
        self,
        obs: Observation,
        rng: np.random.Generator,
        camera: CameraSpec | None = None,
        *,
        mask_kernel: int = 0,
        depth_noise_std: float = 0.0,
        on_empty: str = "raise",
    ) -> SceneClouds:
        """Segment a rendered view `obs` (taken with `camera`, default the scene's) into clouds."""
        spec = camera if camera is not None else self._scene.camera
        assert spec is not None
        return segment_clouds(
            obs.depth,
            obs.seg,
            obs.intrinsics,
            obs.world_from_camera,
            obs.names,
            rng,
            mask_kernel=mask_kernel,
            depth_noise_std=depth_noise_std,
            max_depth=spec.far * 0.999,
            on_empty="flag" if on_empty == "flag" else "raise",
        )

    # ----------------------------------------------------------------- primitives
    def apply_action(self, action: Action) -> PrimitiveResult:
        """Execute ``action`` (see :meth:`apply`)."""
        return self.apply(action.primitive, action.obj, action.target, action.params)

    def apply(
        self, primitive: str, obj: str, target: str, params: tuple[float, ...]
    ) -> PrimitiveResult:
        """Teleport-execute a primitive, settle the physics, and report the outcome.

        pick_and_place(obj, surface, x, y): obj's centre goes to (x, y) and z = the surface's
        support height (top face; inner floor of bowls, bin and drawer) + obj's half height +
        PLACE_CLEARANCE; objects inside obj travel with it. pick_and_toss(obj, bin, x, y): the same
        into the bin. open/close(drawer, displacement): the drawer joint moves by ±displacement
        (clipped to its limits); objects in or on the drawer move with it.
        """
        if primitive not in PRIMITIVES:
            raise ValueError(f"unknown primitive {primitive!r}; known: {', '.join(PRIMITIVES)}")
        expected = len(PRIMITIVE_PARAMETERS[primitive])
        if len(params) != expected:
            raise ValueError(f"{primitive} takes {expected} parameters, got {len(params)}")
        action = Action(primitive, obj, target, tuple(float(v) for v in params))
        rel = self._relations(self._fact_parts)
        names = rel.names
        inside = rel.spatial[..., 8]
        on = rel.spatial[..., 4] & rel.spatial[..., 6]
        part = self._part(obj)
        before = {pt.name: (pt.position.copy(), pt.quat.copy()) for pt in self._parts if pt.movable}
        if primitive in ("pick_and_place", "pick_and_toss"):
            if not part.movable:
                raise ValueError(f"{primitive}: {obj!r} is not movable")
            support = self._part(target)
            if support is part:
                raise ValueError(f"{primitive}: cannot place {obj!r} on itself")
            lower, upper = self.aabbs((obj, target))
            # The body origin need not be the centre of its world AABB (a tilted mesh).
            bottom_to_origin = part.position[2] - lower[0, 2]
            if support.movable and support.cls not in CONTAINER_CLASSES:
                top = upper[1, 2]  # stacking on an object: its top face
            else:
                top = lower[1, 2] + support.support
            goal = np.array([params[0], params[1], top + bottom_to_origin + PLACE_CLEARANCE])
            delta = goal - part.position
            carried = [names[i] for i in np.flatnonzero(inside[:, names.index(obj)])]
            moved = (obj, *carried)
            for name in moved:
                pt = self._part(name)
                self._set_object_pose(pt, pt.position + delta, pt.quat)
        else:
            if part.cls != "drawer":
                raise ValueError(f"{primitive}: {obj!r} is not a drawer")
            sign = 1.0 if primitive == "open" else -1.0
            old = self.drawer_opening
            self._set_drawer(old + sign * params[0])
            shift = np.array([0.0, -(self.drawer_opening - old), 0.0])
            d = names.index(obj)
            riders = {int(i) for i in np.flatnonzero(inside[:, d] | on[:, d])}
            riders |= {int(i) for r in list(riders) for i in np.flatnonzero(inside[:, r])}
            moved = tuple(
                names[i] for i in sorted(riders) if self._parts[self._fact_parts[i]].movable
            )
            for name in moved:
                pt = self._part(name)
                self._set_object_pose(pt, pt.position + shift, pt.quat)
            goal = part.position.copy()
        movers = tuple(self._index[n] for n in moved) if moved else ()
        penetration = self._penetration(movers)
        commanded = goal.copy()
        after_teleport = {pt.name: pt.position.copy() for pt in self._parts if pt.movable}
        for _ in range(self.settle_steps):
            p.stepSimulation(physicsClientId=self._client)
        self._sync()
        fell, disturbed = [], []
        for pt in self._parts:
            if not pt.movable:
                continue
            start = after_teleport[pt.name]
            tilt = _tilt_deg(before[pt.name][1], pt.quat)
            if start[2] - pt.position[2] > FALL_DROP or tilt > FALL_TILT_DEG:
                fell.append(pt.name)
            elif pt.name not in moved and np.linalg.norm(pt.position - start) > DISTURB_DISTANCE:
                disturbed.append(pt.name)
        achieved = self._part(obj).position
        return PrimitiveResult(
            action,
            tuple(moved),
            (float(commanded[0]), float(commanded[1]), float(commanded[2])),
            (float(achieved[0]), float(achieved[1]), float(achieved[2])),
            penetration,
            tuple(fell),
            tuple(disturbed),
            not fell and penetration <= PENETRATION_TOLERANCE,
        )

    def _penetration(self, movers: tuple[int, ...]) -> float:
        """Deepest overlap (m, ≥ 0) between the moved bodies and any other body."""
        if not movers:
            return 0.0
        everything = tuple(range(len(self._parts)))
        dist = self._distances(everything)
        return float(max(0.0, -dist[list(movers)].min()))

    # ----------------------------------------------------------------- random actions
    def random_action(self, rng: np.random.Generator) -> Action:
        """A random primitive with sensible continuous parameters for this scene.

        Mostly pick-and-place onto the shelves and the table in front of the cupboard (so the
        data shows informative relation changes); also into bowls, an open drawer, the bin, and
        drawer open/close. Positions are uniform over the target's free footprint.
        """
        choices: list[tuple[str, float]] = [("pick_and_place", 0.75)]
        if BIN in self._index:
            choices.append(("pick_and_toss", 0.08))
        if self._drawer_joint is not None:
            choices += [("open", 0.1), ("close", 0.07)]
        weights = np.array([w for _, w in choices])
        primitive = choices[int(rng.choice(len(choices), p=weights / weights.sum()))][0]
        if primitive in ("open", "close"):
            assert self._drawer_joint is not None
            return Action(
                primitive, DRAWER, DRAWER, (float(rng.uniform(0.03, self._drawer_joint[1])),)
            )
        obj = self.movable_names[int(rng.integers(len(self.movable_names)))]
        if primitive == "pick_and_toss":
            x, y = self._sample_on(BIN, obj, rng)
            return Action(primitive, obj, BIN, (x, y))
        targets = self._place_targets(obj)
        weights = np.array([w for _, w in targets])
        target = targets[int(rng.choice(len(targets), p=weights / weights.sum()))][0]
        x, y = self._sample_on(target, obj, rng)
        return Action(primitive, obj, target, (x, y))

    def _place_targets(self, obj: str) -> list[tuple[str, float]]:
        targets: list[tuple[str, float]] = [(TABLE, 0.3)]
        if SHELF_LOW in self._index:
            targets += [(SHELF_LOW, 0.45), (SHELF_HIGH, 0.15)]
        if self._drawer_joint is not None and self.drawer_opening > 0.08:
            targets.append((DRAWER, 0.1))
        for part in self._parts:
            if part.movable and part.cls in CONTAINER_CLASSES and part.name != obj:
                targets.append((part.name, 0.1))
        return targets

    def _sample_on(self, target: str, obj: str, rng: np.random.Generator) -> tuple[float, float]:
        """(x, y) on ``target``'s exposed footprint where ``obj``'s footprint fits."""
        lower, upper = self.aabbs((obj, target))
        half = (upper[0, :2] - lower[0, :2]) / 2 + 0.005
        lo, hi = lower[1, :2].copy(), upper[1, :2].copy()
        part = self._part(target)
        if target == TABLE:
            # The table is huge: use the strip in front of the cupboard (or of the origin).
            cup = self._scene.environment.cupboard
            cx, front, width = (
                (0.0, 0.0, 0.6) if cup is None else (cup.centre[0], cup.front_y, cup.width)
            )
            lo = np.array([cx - width / 2 - 0.1, front - 0.4])
            hi = np.array([cx + width / 2 + 0.1, front - 0.03])
        elif part.cls in CONTAINER_CLASSES:
            centre = (lo + hi) / 2
            return (
                float(centre[0] + rng.uniform(-0.01, 0.01)),
                float(centre[1] + rng.uniform(-0.01, 0.01)),
            )
        elif target == DRAWER:
            cab = self._scene.environment.cabinet
            assert cab is not None
            hi[1] = min(hi[1], cab.centre[1] - cab.depth / 2)  # exposed part of the tray only
        lo, hi = lo + half, hi - half
        hi = np.maximum(hi, lo)
        return (float(rng.uniform(lo[0], hi[0])), float(rng.uniform(lo[1], hi[1])))


def _tilt_deg(q0: np.ndarray, q1: np.ndarray) -> float:
    """Angle (degrees) between the body z axes of two orientations (xyzw)."""
    z0 = quat_to_matrix(q0)[:, 2]
    z1 = quat_to_matrix(q1)[:, 2]
    return math.degrees(math.acos(float(np.clip(z0 @ z1, -1.0, 1.0))))
