"""Pinhole camera model shared by the renderer and the back-projection.

Camera frame: OpenCV convention (x right, y down, z forward), metres. Pixel (u, v) is column u,
row v from the top-left; its centre back-projects through ``((u - cx) / fx, (v - cy) / fy, 1)``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PinholeIntrinsics:
    """Image size (pixels) and pinhole parameters (pixels)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float


@functools.lru_cache(maxsize=16)
def pixel_rays(intrinsics: PinholeIntrinsics) -> np.ndarray:
    """Per-pixel ray directions with unit z, (H·W, 3) float32, camera frame, row-major order.

    Cached per intrinsics so back-projection is one multiply per pixel.
    """
    u = (np.arange(intrinsics.width, dtype=np.float32) - intrinsics.cx) / intrinsics.fx
    v = (np.arange(intrinsics.height, dtype=np.float32) - intrinsics.cy) / intrinsics.fy
    rays = np.empty((intrinsics.height, intrinsics.width, 3), dtype=np.float32)
    rays[..., 0] = u[None, :]
    rays[..., 1] = v[:, None]
    rays[..., 2] = 1.0
    rays.flags.writeable = False
    return rays.reshape(-1, 3)


def backproject(
    depth: np.ndarray,
    pixels: np.ndarray,
    intrinsics: PinholeIntrinsics,
    world_from_camera: np.ndarray,
) -> np.ndarray:
    """World points of the flat pixel indices ``pixels`` (K,) of ``depth`` (H, W) z-depth in metres.

    world_from_camera: (4, 4) rigid transform (OpenCV camera axes). Returns (K, 3) float32, world.
    """
    rays = pixel_rays(intrinsics)[pixels]
    z = depth.reshape(-1)[pixels].astype(np.float32)
    cam = rays * z[:, None]
    rot = world_from_camera[:3, :3].astype(np.float32)
    trans = world_from_camera[:3, 3].astype(np.float32)
    return np.asarray(cam @ rot.T + trans, dtype=np.float32)
