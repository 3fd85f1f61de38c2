"""Shapes of objects and environment parts, shared by the PyBullet world and the fcl queries.

Every body is a set of convex pieces (boxes, cylinders, convex hulls of meshes) in the body
frame. The body frame sits at the centre of the body's local axis-aligned bounding box, so a body of
``size`` (x, y, z) always spans ``±size/2`` in its own frame, whatever its class; scene generation
and packing plan with that box. The world (predicates, placement heights) uses the exact world AABB
of the shape itself (:func:`hull_points`, :func:`hull_aabbs`): the rotated size box is loose once a
body tilts or turns (a mesh leaning 25° on a shelf has a box corner 1–2 cm below the board, which
made it "not above" the shelf).

Frames: world frame, z up, metres. Quaternions are (x, y, z, w), as PyBullet uses them.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Final, Literal

import fcl
import numpy as np
import pybullet_data

from p2p_tamp.convex import convex_geometry, convex_hull

#: Movable object classes a scene may contain. Names are ``<class>_<k>`` (e.g. ``cup_1``).
OBJECT_CLASSES: Final = ("box", "cylinder", "cup", "bowl", "mug", "mesh")
#: Classes whose shape is a triangle mesh; ``mug`` always uses pybullet_data's mug.
MESH_CLASSES: Final = ("mug", "mesh")
#: Mesh file (relative to pybullet_data) of the classes with a fixed mesh.
FIXED_MESHES: Final = {"mug": "objects/mug.obj"}
#: Classes that hold other objects; pick-and-place onto them drops to the inner floor.
CONTAINER_CLASSES: Final = ("bowl",)

#: Bowl wall and floor thickness (m) and the number of wall segments of its polygon.
BOWL_WALL: Final = 0.008
BOWL_WALLS: Final = 8


@dataclass(frozen=True)
class Piece:
    """One primitive piece of a body, placed in the body frame.

    ``dims`` is (hx, hy, hz) half extents for a box, (radius, height) for a cylinder (axis z),
    and (sx, sy, sz) scale for a mesh. ``offset`` (3,) and ``quat`` (4, xyzw) place it in the body.
    """

    kind: Literal["box", "cylinder", "mesh"]
    dims: tuple[float, ...]
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quat: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    mesh_file: str = ""


@dataclass(frozen=True, eq=False)
class MeshData:
    """A mesh's ``vertices`` (V, 3) float64 in the file's frame (its collision shape is their hull)."""

    vertices: np.ndarray

    @property
    def lower(self) -> np.ndarray:
        """(3,) minimum corner of the mesh's bounding box."""
        return np.asarray(self.vertices.min(axis=0))

    @property
    def upper(self) -> np.ndarray:
        """(3,) maximum corner of the mesh's bounding box."""
        return np.asarray(self.vertices.max(axis=0))


def resolve_mesh_path(mesh: str) -> Path:
    """A mesh path as written in a scene: relative to pybullet_data, or absolute."""
    path = Path(mesh)
    return path if path.is_absolute() else Path(pybullet_data.getDataPath()) / path


@functools.lru_cache(maxsize=256)
def load_obj(mesh: str) -> MeshData:
    """Parse the vertices of a Wavefront OBJ (faces are not needed: bodies collide as hulls)."""
    with resolve_mesh_path(mesh).open() as handle:
        vertices = [
            [float(v) for v in line.split()[1:4]] for line in handle if line.startswith("v ")
        ]
    if len(vertices) < 4:
        raise ValueError(f"mesh {mesh!r} has fewer than 4 vertices")
    points = np.asarray(vertices, dtype=np.float64)
    if not np.all(np.isfinite(points)):  # pybullet_data's random_urdfs/168 has NaN vertices
        raise ValueError(f"mesh {mesh!r} has non-finite vertices")
    return MeshData(points)


def mesh_file_for(cls: str, mesh: str) -> str:
    """The mesh file an object of class ``cls`` uses (``mesh`` is only read for class ``mesh``)."""
    return FIXED_MESHES.get(cls, mesh)


def quat_about_z(yaw: float) -> tuple[float, float, float, float]:
    """Quaternion (xyzw) of a rotation by ``yaw`` radians about the world z axis."""
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


def quat_to_matrix(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) from quaternions (..., 4) in xyzw order."""
    q = np.asarray(quat, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    # filled in place: nested np.stack cost more than the arithmetic on the few bodies of a scene
    out = np.empty((*q.shape[:-1], 3, 3))
    out[..., 0, 0] = 1 - 2 * (y * y + z * z)
    out[..., 0, 1] = 2 * (x * y - z * w)
    out[..., 0, 2] = 2 * (x * z + y * w)
    out[..., 1, 0] = 2 * (x * y + z * w)
    out[..., 1, 1] = 1 - 2 * (x * x + z * z)
    out[..., 1, 2] = 2 * (y * z - x * w)
    out[..., 2, 0] = 2 * (x * z - y * w)
    out[..., 2, 1] = 2 * (y * z + x * w)
    out[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return out


def _rotation(quat: np.ndarray | tuple[float, ...]) -> np.ndarray:
    """One quaternion (xyzw) to a 3×3 matrix; scalar arithmetic, several times faster than the
    batched :func:`quat_to_matrix` on a single quaternion (set_pose is on the simulator's hot path)."""
    x, y, z, w = (float(v) for v in quat)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def world_aabbs(
    positions: np.ndarray, quats: np.ndarray, sizes: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """World AABBs of bodies that span ``±size/2`` in their own frame.

    positions (N, 3), quats (N, 4) xyzw, sizes (N, 3) → (lower (N, 3), upper (N, 3)), world frame.
    """
    rot = quat_to_matrix(quats)
    half = np.einsum("nij,nj->ni", np.abs(rot), 0.5 * np.asarray(sizes, dtype=np.float64))
    pos = np.asarray(positions, dtype=np.float64)
    return pos - half, pos + half


def _bowl_pieces(size: tuple[float, float, float]) -> tuple[Piece, ...]:
    """A bowl as a floor plus a ring of wall boxes on an octagon inscribed in the size's ellipse.

    The octagon has flat sides facing ±x and ±y, so its outer faces touch ``±size/2``.
    """
    sx, sy, sz = size
    t = BOWL_WALL
    pieces = [Piece("box", (sx / 2 - t, sy / 2 - t, t / 2), (0.0, 0.0, -sz / 2 + t / 2))]
    scale = 1.0 / math.cos(math.pi / BOWL_WALLS)
    corners = [
        (
            sx / 2 * scale * math.cos(math.pi / BOWL_WALLS * (2 * k - 1)),
            sy / 2 * scale * math.sin(math.pi / BOWL_WALLS * (2 * k - 1)),
        )
        for k in range(BOWL_WALLS + 1)
    ]
    for (x0, y0), (x1, y1) in itertools.pairwise(corners):
        length = math.hypot(x1 - x0, y1 - y0)
        yaw = math.atan2(y1 - y0, x1 - x0)
        # Move the wall inwards by half its thickness so its outer face lies on the polygon edge.
        nx, ny = math.sin(yaw), -math.cos(yaw)
        centre = ((x0 + x1) / 2 - nx * t / 2, (y0 + y1) / 2 - ny * t / 2, 0.0)
        pieces.append(Piece("box", (length / 2, t / 2, sz / 2), centre, quat_about_z(yaw)))
    return tuple(pieces)


def object_pieces(cls: str, size: tuple[float, float, float], mesh: str = "") -> tuple[Piece, ...]:
    """The pieces of a movable object of class ``cls`` whose bounding box is ``size`` (m)."""
    sx, sy, sz = size
    if cls == "box":
        return (Piece("box", (sx / 2, sy / 2, sz / 2)),)
    if cls in ("cylinder", "cup"):
        return (Piece("cylinder", (min(sx, sy) / 2, sz)),)
    if cls == "bowl":
        return _bowl_pieces(size)
    if cls in MESH_CLASSES:
        path = mesh_file_for(cls, mesh)
        data = load_obj(path)
        extent = np.maximum(data.upper - data.lower, 1e-9)
        scale = np.asarray(size) / extent
        # Shift the mesh so the centre of its scaled bounding box is the body origin.
        centre = -(data.upper + data.lower) / 2 * scale
        offset = (float(centre[0]), float(centre[1]), float(centre[2]))
        return (Piece("mesh", tuple(float(s) for s in scale), offset, mesh_file=path),)
    raise ValueError(f"unknown object class {cls!r}; known: {', '.join(OBJECT_CLASSES)}")


def container_floor(cls: str) -> float:
    """Height of a container's inner floor above its bottom face (m); 0 for non-containers."""
    return BOWL_WALL if cls in CONTAINER_CLASSES else 0.0


#: Sides of the prism that stands in for a cylinder in :func:`hull_points`. It is circumscribed,
#: so its bounding box exceeds the cylinder's by at most r·(1/cos(π/32) − 1) ≈ 0.5 % of r.
CYLINDER_SIDES: Final = 32


def hull_points(pieces: tuple[Piece, ...]) -> np.ndarray:
    """(P, 3) points in the body frame whose convex hull is the body's collision shape.

    Boxes give their corners, meshes their hull vertices (bodies collide as hulls), cylinders a
    circumscribed :data:`CYLINDER_SIDES`-sided prism. The world AABB of these points at any pose is
    the body's own AABB (:func:`hull_aabbs`).
    """
    out = []
    for piece in pieces:
        if piece.kind == "box":
            signs = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))
            local = signs * np.asarray(piece.dims)
        elif piece.kind == "cylinder":
            radius, height = piece.dims
            angle = 2 * np.pi * np.arange(CYLINDER_SIDES) / CYLINDER_SIDES
            ring = (
                radius
                / math.cos(math.pi / CYLINDER_SIDES)
                * np.stack([np.cos(angle), np.sin(angle)], -1)
            )
            local = np.concatenate(
                [np.column_stack([ring, np.full(len(ring), z)]) for z in (-height / 2, height / 2)]
            )
        else:
            local = _mesh_hull(piece)[0]
        rotation = quat_to_matrix(np.asarray(piece.quat, dtype=np.float64)[None])[0]
        out.append(local @ rotation.T + np.asarray(piece.offset))
    return np.concatenate(out)


def hull_aabbs(
    hulls: list[np.ndarray], positions: np.ndarray, quats: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Exact world AABBs of bodies given their :func:`hull_points`.

    hulls: N arrays (P_i, 3), body frame; positions (N, 3), quats (N, 4) xyzw
    → (lower (N, 3), upper (N, 3)), world frame.
    """
    rotations = quat_to_matrix(np.asarray(quats, dtype=np.float64))
    world = [
        hull @ rotation.T + position
        for hull, rotation, position in zip(hulls, rotations, positions, strict=True)
    ]
    return np.stack([w.min(0) for w in world]), np.stack([w.max(0) for w in world])


@functools.lru_cache(maxsize=512)
def _mesh_hull(piece: Piece) -> tuple[np.ndarray, np.ndarray]:
    """Convex hull (vertices, triangles) of a mesh piece, scaled, in the piece's frame. Cached:
    the fcl shape and :func:`hull_points` both need it for every body built from the piece."""
    return convex_hull(load_obj(piece.mesh_file).vertices * np.asarray(piece.dims))


@functools.lru_cache(maxsize=512)
def _fcl_geometry(piece: Piece) -> fcl.CollisionGeometry:
    if piece.kind == "box":
        return fcl.Box(*(2.0 * d for d in piece.dims))
    if piece.kind == "cylinder":
        return fcl.Cylinder(piece.dims[0], piece.dims[1])
    # PyBullet collides a dynamic body's mesh as its convex hull; fcl does the same here, which
    # also gives true penetration depths (fcl reports mesh–mesh overlaps of triangle soups as 0).
    return convex_geometry(*_mesh_hull(piece))


@dataclass(eq=False)
class FclBody:
    """fcl objects of one body; :meth:`set_pose` moves every piece with the body.

    Mutable on purpose: it mirrors a simulator body whose pose changes.
    """

    pieces: tuple[Piece, ...]
    objects: tuple[fcl.CollisionObject, ...]
    # Pieces never move within their body: (rotation, offset) per piece, computed once.
    _local: list[tuple[np.ndarray, np.ndarray]] = field(
        default_factory=list, init=False, repr=False
    )

    @classmethod
    def build(cls, pieces: tuple[Piece, ...]) -> FclBody:
        """fcl collision objects for ``pieces``, placed at the identity pose."""
        objects = tuple(
            fcl.CollisionObject(_fcl_geometry(p), fcl.Transform(np.eye(3), np.zeros(3)))
            for p in pieces
        )
        body = cls(pieces, objects)
        body.set_pose(np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]))
        return body

    def set_pose(self, position: np.ndarray, quat: np.ndarray) -> None:
        """Place the body frame at ``position`` (3,) with orientation ``quat`` (4, xyzw)."""
        rot = _rotation(quat)
        pos = np.asarray(position, dtype=np.float64)
        if not self._local:
            self._local = [
                (_rotation(p.quat), np.asarray(p.offset, np.float64)) for p in self.pieces
            ]
        for (local, offset), obj in zip(self._local, self.objects, strict=True):
            obj.setTransform(fcl.Transform(rot @ local, pos + rot @ offset))


_SIGNED = fcl.DistanceRequest(enable_signed_distance=True)


def body_distance(a: FclBody, b: FclBody) -> float:
    """Smallest signed distance (m) between two bodies; negative is penetration depth.

    Every piece is convex (box, cylinder, or a mesh's convex hull), so fcl's GJK/EPA gives
    signed distances for every pair.
    """
    return min(
        fcl.distance(oa, ob, _SIGNED, fcl.DistanceResult()) for oa in a.objects for ob in b.objects
    )
