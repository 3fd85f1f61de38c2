"""A PyBullet world built from a :class:`~p2p_tamp.sim.scene.Scene`: state, ground-truth
predicates and PDDL facts, rendering, and the primitives' execution (:meth:`World.apply_action`;
what it reports is :mod:`p2p_tamp.sim.execution`'s).

Each :class:`World` owns one PyBullet DIRECT client and passes its id to every call, so worker
processes can each run their own world. Bodies (:mod:`p2p_tamp.sim.bodies`) are built once;
:meth:`World.reset` to a scene with the same objects and environment only resets poses and the
drawer joint.
"""

from __future__ import annotations

import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from types import TracebackType
from typing import Final

import numpy as np

from p2p_tamp.perception.camera import PinholeIntrinsics
from p2p_tamp.perception.cleaning import MaskCleaning
from p2p_tamp.perception.clouds import SceneClouds, segment_clouds
from p2p_tamp.sim import camera as cam
from p2p_tamp.sim.bodies import (
    Part,
    ShapeCache,
    build_cabinet,
    build_object,
    build_static,
    read_pose,
    set_pose,
)
from p2p_tamp.sim.bullet import p
from p2p_tamp.sim.environment import BIN, DRAWER, SHELF_HIGH, SHELF_LOW, TABLE, environment_parts
from p2p_tamp.sim.execution import (
    DISTURB_DISTANCE,
    FALL_DROP,
    FALL_TILT_DEG,
    PLACE_CLEARANCE,
    SETTLE_STEPS,
    PrimitiveResult,
    tilt_deg,
)
from p2p_tamp.sim.geometry import CONTAINER_CLASSES, body_distance, hull_aabbs
from p2p_tamp.sim.predicates import CONTACT_DISTANCE, TrueRelations, compute_relations, pddl_facts
from p2p_tamp.sim.scene import CameraSpec, Scene, validate_scene
from p2p_tamp.symbolic.records import Fact
from p2p_tamp.vocabulary import PENETRATION_TOLERANCE, PRIMITIVE_PARAMETERS, PRIMITIVES, PlanStep

__all__ = ["Observation", "PrimitiveResult", "World"]

#: Physics step (s).
TIME_STEP: Final = 1.0 / 240.0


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
        self._shapes: ShapeCache = {}
        self._parts: list[Part] = []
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
            set_pose(self._client, part, np.asarray(obj.position), np.asarray(obj.orientation))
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
            self._parts.append(build_object(c, self._shapes, obj))
        cabinet = scene.environment.cabinet
        for env_part in environment_parts(scene.environment):
            if env_part.cls == "cabinet":
                continue  # one URDF body with the drawer, built at the drawer's (segment) slot
            if env_part.name == DRAWER:
                assert cabinet is not None
                shell, drawer = build_cabinet(c, self._shapes, cabinet, Path(self._tmp.name))
                self._parts += [shell, drawer]
                self._drawer_closed = drawer.position.copy()
                self._drawer_joint = (drawer.body, cabinet.max_opening, 0.0)
            else:
                self._parts.append(build_static(c, self._shapes, env_part))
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
        if cabinet is not None:
            self._set_drawer(cabinet.opening)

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

    def has_part(self, name: str) -> bool:
        """Whether the world has a body (or the drawer link) called ``name``: the segments and
        also parts that are not segments (bin_1, cabinet_1, cupboard_frame, a hidden table)."""
        return name in self._index

    @property
    def drawer_opening(self) -> float:
        """Current drawer joint position (m); 0 without a drawer."""
        return 0.0 if self._drawer_joint is None else self._drawer_joint[2]

    def _part(self, name: str) -> Part:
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

    # ----------------------------------------------------------------- ground truth
    def _relations(self, idx: tuple[int, ...]) -> TrueRelations:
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

    def _fact_relations(self) -> TrueRelations:
        """Relations over the segments plus the bin and a hidden table (what facts can name)."""
        return self._relations(self._fact_parts)

    def ground_truth(self) -> TrueRelations:
        """Predicates over :attr:`object_names` (see :mod:`p2p_tamp.sim.predicates`)."""
        return self._fact_relations().subset(self.object_names)

    def pddl_facts(self) -> tuple[Fact, ...]:
        """PDDL facts (on, inside, blocking, opened, closed) over the segments plus the bin and
        table, sorted; ``Fact("blocking", (a, b))`` means a blocks b."""
        return pddl_facts(self._fact_relations())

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
        cleaning: MaskCleaning | None = None,
        kinds: Mapping[str, str] | None = None,
        on_empty: str = "raise",
    ) -> SceneClouds:
        """Render and segment: per-object clouds (M, 128, 3) float32, world frame."""
        return self.clouds(
            self.render(camera),
            rng,
            camera,
            mask_kernel=mask_kernel,
            depth_noise_std=depth_noise_std,
            cleaning=cleaning,
            kinds=kinds,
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
        cleaning: MaskCleaning | None = None,
        kinds: Mapping[str, str] | None = None,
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
            cleaning=cleaning,
            kinds=kinds,
            max_depth=spec.far * 0.999,
            on_empty="flag" if on_empty == "flag" else "raise",
        )

    # ----------------------------------------------------------------- primitives
    def apply_action(self, action: PlanStep) -> PrimitiveResult:
        """Teleport-execute ``action``, settle the physics, and report the outcome.

        pick_and_place(obj, surface, x, y): obj's centre goes to (x, y) and z = the surface's
        support height (top face; inner floor of bowls, bin and drawer) + obj's half height +
        PLACE_CLEARANCE; objects inside obj travel with it. pick_and_toss(obj, bin, x, y): the same
        into the bin. open/close(drawer, displacement): the drawer joint moves by ±displacement
        (clipped to its limits); objects in or on the drawer move with it.
        """
        primitive, obj = action.primitive, action.object
        target = action.target if action.target is not None else obj
        if primitive not in PRIMITIVES:
            raise ValueError(f"unknown primitive {primitive!r}; known: {', '.join(PRIMITIVES)}")
        expected = len(PRIMITIVE_PARAMETERS[primitive])
        if len(action.params) != expected:
            raise ValueError(f"{primitive} takes {expected} parameters, got {len(action.params)}")
        params = tuple(float(v) for v in action.params)
        action = PlanStep(primitive, obj, action.target, params)
        start_quat = {pt.name: pt.quat.copy() for pt in self._movable_parts()}
        if primitive in ("pick_and_place", "pick_and_toss"):
            moved, goal = self._teleport(primitive, obj, target, params)
        else:
            rel = self._fact_relations()
            names = rel.names
            inside = rel.relation("inside")
            on = rel.relation("above") & rel.relation("contact")
            movable = rel.relation("movable")
            part = self._part(obj)
            if part.cls != "drawer":
                raise ValueError(f"{primitive}: {obj!r} is not a drawer")
            sign = 1.0 if primitive == "open" else -1.0
            old = self.drawer_opening
            self._set_drawer(old + sign * params[0])
            shift = np.array([0.0, -(self.drawer_opening - old), 0.0])
            d = names.index(obj)
            # Riders: what is in or on the drawer, and what is inside those (a cup in a bowl).
            riders = {int(i) for i in np.flatnonzero(inside[:, d] | on[:, d])}
            riders |= {int(i) for r in list(riders) for i in np.flatnonzero(inside[:, r])}
            moved = tuple(names[i] for i in sorted(riders) if movable[i])
            for name in moved:
                self._shift(name, shift)
            goal = part.position.copy()
        penetration, overlaps = self._penetration(moved)
        commanded = goal.copy()
        after_teleport = {pt.name: pt.position.copy() for pt in self._movable_parts()}
        fell, disturbed = self._settle_and_compare(after_teleport, start_quat, moved)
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
            overlaps,
        )

    def probe(self, action: PlanStep) -> np.ndarray:
        """The (S, S) segment overlaps (m, ≥ 0, `PrimitiveResult.overlaps`) right after
        pick_and_place ``action``'s teleport, without settling; the world is put back as it was.
        What a learned interpenetration predicate is taught, at placements a CEM would try."""
        if action.primitive != "pick_and_place" or action.target is None:
            raise ValueError(f"probe: only pick_and_place is probed, got {action.primitive}")
        before = {pt.name: (pt.position.copy(), pt.quat.copy()) for pt in self._movable_parts()}
        moved, _ = self._teleport(action.primitive, action.object, action.target, action.params)
        try:
            return self._penetration(moved)[1]
        finally:
            for name in moved:
                set_pose(self._client, self._part(name), *before[name])

    def _teleport(
        self, primitive: str, obj: str, target: str, params: tuple[float, ...]
    ) -> tuple[tuple[str, ...], np.ndarray]:
        """Put ``obj``'s centre at params' (x, y) on ``target``'s support, and what is inside it
        with it; the objects moved and obj's new position."""
        part = self._part(obj)
        if not part.movable:
            raise ValueError(f"{primitive}: {obj!r} is not movable")
        support = self._part(target)
        if support is part:
            raise ValueError(f"{primitive}: cannot place {obj!r} on itself")
        rel = self._fact_relations()
        lower, upper = self.aabbs((obj, target))
        # The body origin need not be the centre of its world AABB (a tilted mesh).
        bottom_to_origin = part.position[2] - lower[0, 2]
        if support.movable and support.cls not in CONTAINER_CLASSES:
            top = upper[1, 2]  # stacking on an object: its top face
        else:
            top = lower[1, 2] + support.support
        goal = np.array([params[0], params[1], top + bottom_to_origin + PLACE_CLEARANCE])
        delta = goal - part.position
        inside = rel.relation("inside")
        carried = [rel.names[i] for i in np.flatnonzero(inside[:, rel.names.index(obj)])]
        moved = (obj, *carried)
        for name in moved:
            self._shift(name, delta)
        return moved, goal

    def _settle_and_compare(
        self,
        positions: dict[str, np.ndarray],
        quats: dict[str, np.ndarray],
        moved: tuple[str, ...],
    ) -> tuple[list[str], list[str]]:
        """Settle; the objects that fell (dropped or tipped from `positions`, `quats`) and
        those not in `moved` that were disturbed."""
        self._settle(self.settle_steps)
        fell, disturbed = [], []
        for pt in self._movable_parts():
            start = positions[pt.name]
            tilt = tilt_deg(quats[pt.name], pt.quat)
            if start[2] - pt.position[2] > FALL_DROP or tilt > FALL_TILT_DEG:
                fell.append(pt.name)
            elif pt.name not in moved and np.linalg.norm(pt.position - start) > DISTURB_DISTANCE:
                disturbed.append(pt.name)
        return fell, disturbed

    def unsettled(self) -> tuple[str, ...]:
        """Objects that fall or slide when the world is left alone (a scene not at rest): settles
        it, so call it on a throwaway one."""
        positions = {pt.name: pt.position.copy() for pt in self._movable_parts()}
        quats = {pt.name: pt.quat.copy() for pt in self._movable_parts()}
        fell, disturbed = self._settle_and_compare(positions, quats, ())
        return tuple(fell + disturbed)

    def apply(
        self, primitive: str, obj: str, target: str, params: tuple[float, ...]
    ) -> PrimitiveResult:
        """Teleport-execute a primitive, settle the physics, and report the outcome (see
        :meth:`apply_action` for what each primitive does)."""
        return self.apply_action(PlanStep(primitive, obj, target, tuple(params)))

    # ----------------------------------------------------------------- the steps of a primitive
    def _movable_parts(self) -> list[Part]:
        return [part for part in self._parts if part.movable]

    def _shift(self, name: str, delta: np.ndarray) -> None:
        """Teleport a movable object by ``delta`` (m), keeping its orientation."""
        part = self._part(name)
        set_pose(self._client, part, part.position + delta, part.quat)

    def _settle(self, steps: int) -> None:
        """Step the physics and read the movable poses back into the mirrors."""
        for _ in range(steps):
            p.stepSimulation(physicsClientId=self._client)
        for part in self._movable_parts():
            read_pose(self._client, part)

    def _penetration(self, names: tuple[str, ...]) -> tuple[float, np.ndarray]:
        """Deepest overlap (m, ≥ 0) between the bodies ``names`` and any other body, and the
        (S, S) overlaps (m, ≥ 0) between the segments."""
        dist = self._distances(tuple(range(len(self._parts))))
        overlap = np.maximum(0.0, -dist)  # +inf (not evaluated: far apart) gives 0
        segments = np.ix_(self._segments, self._segments)
        deepest = overlap[[self._index[n] for n in names]].max() if names else 0.0
        return float(deepest), overlap[segments].astype(np.float32)
