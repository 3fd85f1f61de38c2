"""The PyBullet bodies of a :class:`~p2p_tamp.sim.world.World`: creating them from scene objects
and environment parts, and the pose mirror (:class:`Part`) the world keeps of each body, so that
geometry queries (AABBs, fcl distances) need no round trip to the simulator.

Every function takes the client id explicitly, so worker processes can each run their own world.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Final

import numpy as np

from p2p_tamp.sim.bullet import p
from p2p_tamp.sim.environment import CabinetSpec, EnvPart, cabinet_parts, cabinet_urdf
from p2p_tamp.sim.geometry import (
    FclBody,
    Piece,
    container_floor,
    hull_points,
    object_pieces,
    resolve_mesh_path,
)
from p2p_tamp.sim.scene import SceneObject

#: Object mass (kg) and friction coefficient.
OBJECT_MASS: Final = 0.2
FRICTION: Final = 0.8

#: Collision and visual shape ids, by what the shape was built from (shared by equal objects).
ShapeCache = dict[tuple[object, ...], tuple[int, int]]

_IDENTITY_QUAT = np.array([0.0, 0.0, 0.0, 1.0])


@dataclass(eq=False)
class Part:
    """A body (or the drawer link) the world tracks; mutable because it mirrors the simulator.

    support: height of the surface things are placed on above the body's bottom (the inner floor
    of bowls, bin and drawer; 0 for solid objects); hull: (P, 3) body-frame hull points, which
    give exact world AABBs at any pose.
    """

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
    hull: np.ndarray


def _shape(
    client: int, shapes: ShapeCache, key: tuple[object, ...], pieces: tuple[Piece, ...]
) -> tuple[int, int]:
    if key in shapes:
        return shapes[key]
    c = client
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
    shapes[key] = (col, vis)
    return col, vis


def build_object(client: int, shapes: ShapeCache, obj: SceneObject) -> Part:
    """A dynamic body for a movable scene object, at its scene pose."""
    pieces = object_pieces(obj.cls, obj.size, obj.mesh)
    col, vis = _shape(client, shapes, (obj.cls, obj.size, obj.mesh), pieces)
    body = p.createMultiBody(
        baseMass=OBJECT_MASS,
        baseCollisionShapeIndex=col,
        baseVisualShapeIndex=vis,
        basePosition=obj.position,
        baseOrientation=obj.orientation,
        physicsClientId=client,
    )
    p.changeVisualShape(body, -1, rgbaColor=obj.color, physicsClientId=client)
    p.changeDynamics(body, -1, lateralFriction=FRICTION, physicsClientId=client)
    part = Part(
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


def build_static(client: int, shapes: ShapeCache, env_part: EnvPart) -> Part:
    """A fixed body for an environment part (shelf, table, frame, bin)."""
    col, vis = _shape(client, shapes, ("env", env_part.name, env_part.pieces), env_part.pieces)
    body = p.createMultiBody(
        baseMass=0.0,
        baseCollisionShapeIndex=col,
        baseVisualShapeIndex=vis,
        basePosition=env_part.origin,
        physicsClientId=client,
    )
    color = {"shelf": (0.85, 0.8, 0.7, 1), "table": (0.5, 0.5, 0.55, 1)}.get(
        env_part.cls, (0.65, 0.6, 0.5, 1)
    )
    p.changeVisualShape(body, -1, rgbaColor=color, physicsClientId=client)
    p.changeDynamics(body, -1, lateralFriction=FRICTION, physicsClientId=client)
    return _env_record(env_part, body, -1)


def build_cabinet(
    client: int, shapes: ShapeCache, spec: CabinetSpec, urdf_dir: Path
) -> tuple[Part, Part]:
    """The cabinet and its drawer as one URDF body (the drawer is link 0 on a prismatic joint),
    written to ``urdf_dir``; returns the cabinet's and the drawer's parts, the drawer closed."""
    cabinet, drawer = cabinet_parts(spec)
    path = urdf_dir / f"cabinet_{len(shapes)}.urdf"
    path.write_text(cabinet_urdf(spec))
    body = p.loadURDF(str(path), cabinet.origin, useFixedBase=True, physicsClientId=client)
    p.changeDynamics(body, 0, lateralFriction=FRICTION, physicsClientId=client)
    return _env_record(cabinet, body, -1), _env_record(drawer, body, 0)


def _env_record(env_part: EnvPart, body: int, link: int) -> Part:
    part = Part(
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


def set_pose(client: int, part: Part, position: np.ndarray, quat: np.ndarray) -> None:
    """Teleport a movable body (at rest) and update its mirror."""
    p.resetBasePositionAndOrientation(
        part.body, position.tolist(), quat.tolist(), physicsClientId=client
    )
    p.resetBaseVelocity(part.body, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], physicsClientId=client)
    part.position = np.asarray(position, dtype=np.float64)
    part.quat = np.asarray(quat, dtype=np.float64)
    part.fcl.set_pose(part.position, part.quat)


def read_pose(client: int, part: Part) -> None:
    """Update a movable body's mirror from the simulator."""
    pos, quat = p.getBasePositionAndOrientation(part.body, physicsClientId=client)
    part.position = np.asarray(pos, dtype=np.float64)
    part.quat = np.asarray(quat, dtype=np.float64)
    part.fcl.set_pose(part.position, part.quat)
