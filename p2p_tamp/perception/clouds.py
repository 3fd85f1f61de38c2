"""Per-object partial-view point clouds from a depth image and a segmentation mask.

Pipeline per segment: (optionally noisy) mask → back-projected world points → farthest-point
sampling to :data:`~p2p_tamp.vocabulary.POINTS_PER_OBJECT` points. Segments with fewer points are
resampled with replacement (every visible point kept once); a segment with no valid point is an
:class:`EmptySegmentError`, or, with ``on_empty="flag"``, a zero cloud marked ``valid = False``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

import fpsample
import numpy as np

from p2p_tamp.perception.camera import PinholeIntrinsics, backproject
from p2p_tamp.perception.cleaning import MaskCleaning, clean_masks
from p2p_tamp.perception.noise import noisy_depth, perturb_mask
from p2p_tamp.vocabulary import POINTS_PER_OBJECT

#: Segments with more points than this are first thinned uniformly at random, which bounds the
#: FPS cost (a table segment can have 30 000 pixels) without changing the sampled shape much.
MAX_FPS_CANDIDATES = 2048


class EmptySegmentError(ValueError):
    """A named segment has no valid depth pixel, so it has no point cloud."""


@dataclass(frozen=True, eq=False)
class SceneClouds:
    """Per-object clouds of one observation.

    names: (M,) object names in slot order; points: (M, 128, 3) float32, world frame, metres;
    visible_pixels: (M,) int64 valid pixels in each (noisy) mask before sampling;
    valid: (M,) bool, False only for segments with no point (flag mode; their points are zero).
    """

    names: tuple[str, ...]
    points: np.ndarray
    visible_pixels: np.ndarray
    valid: np.ndarray

    def cloud(self, name: str) -> np.ndarray:
        """(128, 3) float32 cloud of ``name``."""
        return np.asarray(self.points[self.names.index(name)])


def sample_points(points: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """Exactly ``n`` rows of ``points`` (K ≥ 1, 3): FPS when K ≥ n, else all + random repeats.

    Returns (n, 3) float32. Deterministic for a given generator state.
    """
    k = len(points)
    if k == 0:
        raise EmptySegmentError("cannot sample from an empty cloud")
    if k > MAX_FPS_CANDIDATES:
        points = points[rng.choice(k, MAX_FPS_CANDIDATES, replace=False)]
        k = MAX_FPS_CANDIDATES
    if k > n:
        start = int(rng.integers(k))
        idx = fpsample.bucket_fps_kdline_sampling(points, n, h=5, start_idx=start).astype(np.int64)
    elif k == n:
        idx = np.arange(n)
    else:
        idx = np.concatenate([np.arange(k), rng.choice(k, n - k, replace=True)])
        rng.shuffle(idx)
    return np.ascontiguousarray(points[idx], dtype=np.float32)


def _perturbed(
    mask: np.ndarray,
    kernel: int,
    rng: np.random.Generator,
    valid_depth: np.ndarray,
    min_points: int,
) -> np.ndarray:
    """The noise model's mask (`perception.noise.perturb_mask`) of `mask` (H, W) bool, on valid
    depth; an erosion that leaves fewer than `min_points` valid pixels is undone, as one that
    erases the mask is: the noise degrades masks, it does not delete an object (a thin or
    half-hidden one eroded by 10 pixels can keep 1 or 2)."""
    noisy = perturb_mask(mask, kernel, rng) & valid_depth
    if np.count_nonzero(noisy) < min_points:
        return mask & valid_depth
    return noisy


def segment_clouds(
    depth: np.ndarray,
    seg: np.ndarray,
    intrinsics: PinholeIntrinsics,
    world_from_camera: np.ndarray,
    names: tuple[str, ...],
    rng: np.random.Generator,
    *,
    num_points: int = POINTS_PER_OBJECT,
    mask_kernel: int = 0,
    depth_noise_std: float = 0.0,
    max_depth: float = 10.0,
    cleaning: MaskCleaning | None = None,
    kinds: Mapping[str, str] | None = None,
    on_empty: Literal["raise", "flag"] = "raise",
    min_points: int = 1,
) -> SceneClouds:
    """Per-object world-frame clouds.

    depth: (H, W) z-depth along the optical axis in metres; seg: (H, W) int, value i < len(names)
    is object ``names[i]``, negative is background; world_from_camera: (4, 4), OpenCV camera axes.
    mask_kernel: 0 for exact masks, 5 / 10 for the paper's small / large mask noise;
    depth_noise_std: Gaussian depth noise (m). Pixels with depth ≤ 0, ≥ ``max_depth`` or non-finite
    (background behind a dilated mask) are not points. cleaning: when set, the masks are
    cleaned before back-projection (:mod:`~p2p_tamp.perception.cleaning`), each by its kind
    in ``kinds`` ("object", "surface"; a name not in it is left as it is; default: all
    objects). A segment with fewer than ``min_points`` valid pixels is empty.
    """
    if depth.shape != seg.shape or depth.shape != (intrinsics.height, intrinsics.width):
        raise ValueError(
            f"depth {depth.shape}, seg {seg.shape} and intrinsics "
            f"({intrinsics.height}, {intrinsics.width}) must agree"
        )
    z = noisy_depth(depth, depth_noise_std, rng)
    valid_depth = np.isfinite(z) & (z > 0.0) & (z < max_depth)
    m = len(names)
    points = np.zeros((m, num_points, 3), dtype=np.float32)
    visible = np.zeros(m, dtype=np.int64)
    valid = np.ones(m, dtype=bool)
    flat_seg = seg.reshape(-1)
    # Cleaning needs every mask at once; without it each mask is drawn as its cloud is made,
    # the order the shipped datasets were generated in.
    masks: list[np.ndarray] = []
    if cleaning is not None:
        masks = [_perturbed(seg == i, mask_kernel, rng, valid_depth, min_points) for i in range(m)]
        every_pixel = np.arange(z.size)
        points_map = backproject(z, every_pixel, intrinsics, world_from_camera).reshape(*z.shape, 3)
        kind_of = [kinds.get(name, "") if kinds is not None else "object" for name in names]
        masks = clean_masks(masks, z, points_map, valid_depth, cleaning, kind_of)
    for i, name in enumerate(names):
        if masks:
            pixels = np.flatnonzero(masks[i])
        elif mask_kernel > 1:
            pixels = np.flatnonzero(_perturbed(seg == i, mask_kernel, rng, valid_depth, min_points))
        else:
            pixels = np.flatnonzero(flat_seg == i)
            pixels = pixels[valid_depth.reshape(-1)[pixels]]
        if len(pixels) < min_points:
            pixels = pixels[:0]
        visible[i] = len(pixels)
        if len(pixels) == 0:
            if on_empty == "raise":
                raise EmptySegmentError(f"object {name!r} (segment {i}) has no visible pixel")
            valid[i] = False
            continue
        world = backproject(z, pixels, intrinsics, world_from_camera)
        points[i] = sample_points(world, num_points, rng)
    return SceneClouds(tuple(names), points, visible, valid)


def segment_points(
    depth: np.ndarray,
    seg: np.ndarray,
    intrinsics: PinholeIntrinsics,
    world_from_camera: np.ndarray,
    segments: int,
    *,
    max_depth: float = 10.0,
    min_points: int = 1,
) -> list[np.ndarray]:
    """Every valid pixel of each of `segments` exact masks back-projected: (N_i, 3) float32,
    world frame, in pixel order, the points :func:`segment_clouds` samples from without noise
    or cleaning (a segment with fewer than ``min_points`` valid pixels gives (0, 3))."""
    z = depth.astype(np.float32, copy=False)
    valid = (np.isfinite(z) & (z > 0.0) & (z < max_depth)).reshape(-1)
    flat = seg.reshape(-1)
    out = []
    for i in range(segments):
        pixels = np.flatnonzero(flat == i)
        pixels = pixels[valid[pixels]]
        if len(pixels) < min_points:
            pixels = pixels[:0]
        out.append(backproject(z, pixels, intrinsics, world_from_camera))
    return out
