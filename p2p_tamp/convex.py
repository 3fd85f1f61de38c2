"""Convex hulls and their fcl shapes, shared by the simulator's bodies (meshes) and the greedy
baseline's hulls of observed clouds: scipy and python-fcl only, no simulator."""

from __future__ import annotations

import fcl
import numpy as np
from scipy.spatial import ConvexHull, QhullError


def convex_hull(vertices: np.ndarray, *, joggle: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Convex hull of a point set: (hull vertices (H, 3), triangles (T, 3) indexing them).

    A flat or degenerate set raises QhullError, unless ``joggle``: then it is joggled by qhull's
    QJ (≈ 1e-11 of its size) into a solid hull. Observed clouds want that (a thin object seen
    edge on gives a few repeated points); a mesh file does not (a flat mesh is a user's error)."""
    try:
        hull = ConvexHull(vertices)
    except QhullError:
        if not joggle:
            raise
        hull = ConvexHull(vertices, qhull_options="QJ")
    used = np.unique(hull.simplices)
    remap = np.full(len(vertices), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return np.asarray(vertices[used]), remap[hull.simplices]


def convex_geometry(vertices: np.ndarray, triangles: np.ndarray) -> fcl.Convex:
    """An fcl convex shape from a hull's vertices (H, 3) and triangles (T, 3) (convex_hull)."""
    faces = np.hstack([np.full((len(triangles), 1), 3), triangles]).ravel()
    return fcl.Convex(vertices, len(triangles), faces)
