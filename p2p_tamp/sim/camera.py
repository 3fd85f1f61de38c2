"""Rendering through PyBullet's TinyRenderer and the matching pinhole model.

The OpenGL matrices PyBullet needs and the OpenCV-style intrinsics/extrinsics perception needs are
derived from the same :class:`~p2p_tamp.sim.scene.CameraSpec`, so back-projected depth lands on
the rendered surfaces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from p2p_tamp.perception.camera import PinholeIntrinsics
from p2p_tamp.sim.bullet import p
from p2p_tamp.sim.scene import CameraSpec


def intrinsics(camera: CameraSpec) -> PinholeIntrinsics:
    """Pinhole parameters of ``camera`` (square pixels; principal point at the image centre).

    Pixel centres sit at integer (u, v), hence ``cx = W/2 − 0.5``.
    """
    f = (camera.height / 2.0) / math.tan(math.radians(camera.fov_deg) / 2.0)
    return PinholeIntrinsics(
        camera.width, camera.height, f, f, camera.width / 2.0 - 0.5, camera.height / 2.0 - 0.5
    )


def world_from_camera(camera: CameraSpec) -> np.ndarray:
    """(4, 4) float64 pose of the camera in the world; camera axes x right, y down, z forward."""
    eye = np.asarray(camera.eye, dtype=np.float64)
    forward = np.asarray(camera.target, dtype=np.float64) - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, np.asarray(camera.up, dtype=np.float64))
    norm = np.linalg.norm(right)
    if norm < 1e-9:
        raise ValueError("camera up vector is parallel to the viewing direction")
    right /= norm
    down = np.cross(forward, right)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = right, down, forward, eye
    return pose


@dataclass(frozen=True, eq=False)
class RawImage:
    """One TinyRenderer frame: rgb (H, W, 3) uint8; depth (H, W) float32 metres along the optical
    axis (``far`` where nothing was hit); body (H, W) int32 body id (−1 background); link (H, W)
    int32 link index (−1 for the base)."""

    rgb: np.ndarray
    depth: np.ndarray
    body: np.ndarray
    link: np.ndarray


def render(client: int, camera: CameraSpec) -> RawImage:
    """Render ``camera`` in ``client`` with TinyRenderer (no GUI, no OpenGL context needed)."""
    view = p.computeViewMatrix(camera.eye, camera.target, camera.up, physicsClientId=client)
    proj = p.computeProjectionMatrixFOV(
        camera.fov_deg,
        camera.width / camera.height,
        camera.near,
        camera.far,
        physicsClientId=client,
    )
    # Link indices cost TinyRenderer a fifth of a frame, and only a body with joints has links
    # other than its base: without one, the plain mask is the same image (link −1 everywhere).
    articulated = any(
        p.getNumJoints(p.getBodyUniqueId(i, physicsClientId=client), physicsClientId=client)
        for i in range(p.getNumBodies(physicsClientId=client))
    )
    _, _, rgba, zbuf, segm = p.getCameraImage(
        camera.width,
        camera.height,
        view,
        proj,
        renderer=p.ER_TINY_RENDERER,
        flags=p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX if articulated else 0,
        physicsClientId=client,
    )
    shape = (camera.height, camera.width)
    rgb = np.asarray(rgba, dtype=np.uint8).reshape(*shape, 4)[..., :3]
    zb = np.asarray(zbuf, dtype=np.float32).reshape(shape)
    near, far = camera.near, camera.far
    depth = (far * near / (far - (far - near) * zb)).astype(np.float32)
    raw = np.asarray(segm, dtype=np.int64).reshape(shape)
    background = raw < 0
    body = np.where(background, -1, raw & ((1 << 24) - 1)).astype(np.int32)
    link = np.where(background, -1, (raw >> 24) - 1).astype(np.int32)
    return RawImage(np.ascontiguousarray(rgb), depth, body, link)


def look_at_camera(
    target: tuple[float, float, float],
    distance: float,
    azimuth_deg: float,
    elevation_deg: float,
    *,
    width: int = 256,
    height: int = 256,
    fov_deg: float = 50.0,
) -> CameraSpec:
    """A camera ``distance`` m from ``target``; azimuth 0 looks along +y, elevation above horizon."""
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    offset = (
        -distance * math.cos(el) * math.sin(az),
        -distance * math.cos(el) * math.cos(az),
        distance * math.sin(el),
    )
    eye = (target[0] + offset[0], target[1] + offset[1], target[2] + offset[2])
    return CameraSpec(eye=eye, target=target, width=width, height=height, fov_deg=fov_deg)


def random_camera(
    rng: np.random.Generator,
    target: tuple[float, float, float],
    *,
    distance: tuple[float, float] = (1.0, 1.4),
    azimuth_deg: tuple[float, float] = (-25.0, 25.0),
    elevation_deg: tuple[float, float] = (10.0, 30.0),
    jitter: float = 0.05,
    width: int = 256,
    height: int = 256,
) -> CameraSpec:
    """A randomised front view of ``target``: distance, azimuth, elevation uniform in the ranges,
    the look-at point jittered by up to ``jitter`` m per axis."""
    t = tuple(float(v + rng.uniform(-jitter, jitter)) for v in target)
    return look_at_camera(
        (t[0], t[1], t[2]),
        float(rng.uniform(*distance)),
        float(rng.uniform(*azimuth_deg)),
        float(rng.uniform(*elevation_deg)),
        width=width,
        height=height,
    )
