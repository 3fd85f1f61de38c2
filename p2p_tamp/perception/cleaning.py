"""Mask cleaning: undo most of what a noisy segmentation mask takes in or leaves out.

The paper's mask noise (appendix, "Noisy Segmentation Masks") erodes or dilates each mask by a
square kernel. On our 256 × 256 views an object is often 20 pixels wide, so kernel 10 moves its
outline by 5 pixels (about 2 cm at 1.2 m): a dilated cylinder's cloud took in the background and
the table behind it (8 cm became 32 cm), an eroded one lost a quarter of its width. Depth tells
the two apart: an object's outline is mostly a depth jump to what lies behind it, while an eroded
outline lies on the object's own smooth surface. :func:`clean_masks` uses that in three steps:

1. **Drop the support rim** (:func:`drop_support_rim`): the table around an object's base is
   smoothly joined to it, so no depth jump cuts it off; in 3D it is the cloud's lowest level
   with nothing of the object above it.
2. **Cut** at depth jumps and keep the mask's main piece (:func:`drop_depth_edges`): removes the
   background a dilated mask took in, and what was joined to the object only through the rim.
3. **Regrow** a mask whose outline is then almost all smooth surface nobody else claims (an
   eroded mask) by up to ``grow`` pixels over that surface (:func:`grow_along_depth`), and cut
   it again.

Only depth and the masks themselves are used, never the true segmentation.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree


@dataclass(frozen=True)
class MaskCleaning:
    """Settings of :func:`clean_masks`; lengths in metres, ``grow`` in pixels.

    jump: neighbouring pixels further apart in depth are on different surfaces;
    smooth_outline: the fraction of a mask's outline on unclaimed smooth surface above which
    the mask is taken as eroded and regrown (exact masks measured ≤ 0.87 on the test catalogue,
    eroded ones ≥ 0.84 for the shelves and ≥ 0.94 for movable objects);
    grow: the most pixels a mask is regrown (kernel 10 erodes 5); crease: regrowth does not
    cross a fold sharper than this (radians);
    depth_margin: how far in median depth a second piece may lie from the main one and be kept
    (a mug's inside lies 6–8 cm behind its front);
    rim_height / rim_reach: see :func:`drop_support_rim`; slab_below / slab_above: see
    :func:`surface_slab`.
    """

    jump: float = 0.03
    smooth_outline: float = 0.9
    grow: int = 5
    crease: float = math.radians(30.0)
    depth_margin: float = 0.1
    rim_height: float = 0.006
    rim_reach: float = 0.005
    slab_below: float = 0.03
    slab_above: float = 0.01

    def __post_init__(self) -> None:
        for name in ("jump", "depth_margin", "rim_height", "rim_reach", "slab_below", "slab_above"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name}: must be > 0 m, got {getattr(self, name)}")
        if not 0.0 < self.smooth_outline <= 1.0:
            raise ValueError(f"smooth_outline: must be in (0, 1], got {self.smooth_outline}")
        if not 0.0 < self.crease <= math.pi:
            raise ValueError(f"crease: must be in (0, π] radians, got {self.crease}")
        if self.grow < 0:
            raise ValueError(f"grow: must be ≥ 0 pixels, got {self.grow}")


_A, _B, _ALL = slice(1, None), slice(None, -1), slice(None)
#: (this pixel, its neighbour) index pairs: the four 4-neighbour directions, then the diagonals.
_SIDES: Final = (
    ((_A, _ALL), (_B, _ALL)),
    ((_B, _ALL), (_A, _ALL)),
    ((_ALL, _A), (_ALL, _B)),
    ((_ALL, _B), (_ALL, _A)),
)
_DIAGONALS: Final = (
    ((_A, _A), (_B, _B)),
    ((_B, _B), (_A, _A)),
    ((_A, _B), (_B, _A)),
    ((_B, _A), (_A, _B)),
)


def smooth_outline_fraction(
    mask: np.ndarray, depth: np.ndarray, free: np.ndarray, jump: float
) -> float:
    """Fraction of ``mask``'s outline pixels (H, W bool) with a ``free`` 4-neighbour outside it
    whose depth (H, W, metres) is within ``jump`` of their own; 0 for an empty mask."""
    outline = np.zeros_like(mask)
    smooth = np.zeros_like(mask)
    with np.errstate(invalid="ignore"):  # inf - inf where both pixels have no depth
        for here, there in _SIDES:
            edge = mask[here] & ~mask[there]
            outline[here] |= edge
            smooth[here] |= edge & free[there] & (np.abs(depth[here] - depth[there]) <= jump)
    return float(smooth.sum()) / max(int(outline.sum()), 1)


def surface_normals(points: np.ndarray) -> np.ndarray:
    """(H, W, 3) unit normals of the surface seen at each pixel, from its points (H, W, 3).

    Along each image axis the shorter of the forward and backward differences is used, so a
    pixel on an object's outline takes its normal from the object, not across the depth jump
    to the background. Zero at the image border and where a neighbour has no point.
    """

    def tangent(axis: int) -> np.ndarray:
        ahead = np.roll(points, -1, axis) - points
        behind = points - np.roll(points, 1, axis)
        with np.errstate(invalid="ignore"):
            shorter = np.linalg.norm(ahead, axis=-1) <= np.linalg.norm(behind, axis=-1)
        return np.where(shorter[..., None], ahead, behind)

    with np.errstate(invalid="ignore"):
        n = np.cross(tangent(1), tangent(0))
        length = np.linalg.norm(n, axis=-1, keepdims=True)
        normals = np.nan_to_num(n / np.where(length > 0, length, np.inf))
    normals[[0, -1]] = 0.0  # np.roll wraps around the border
    normals[:, [0, -1]] = 0.0
    return normals


def smooth_links(
    depth: np.ndarray, normals: np.ndarray, jump: float, crease: float
) -> tuple[np.ndarray, ...]:
    """Per 8-neighbour direction of `_SIDES + _DIAGONALS`, whether a pixel and that neighbour
    lie on one smooth surface: depths (H, W, metres) within ``jump`` and normals (H, W, 3)
    within ``crease`` radians. The crease is what tells a shelf board from the cabinet's side
    wall it meets, which depth alone would not."""
    cos = math.cos(crease)
    links = []
    with np.errstate(invalid="ignore"):  # inf - inf where neither pixel has a depth
        for here, there in _SIDES + _DIAGONALS:
            smooth = np.abs(depth[here] - depth[there]) <= jump
            links.append(
                smooth & (np.einsum("...k,...k->...", normals[here], normals[there]) >= cos)
            )
    return tuple(links)


def grow_along_depth(
    mask: np.ndarray, links: Sequence[np.ndarray], free: np.ndarray, steps: int
) -> np.ndarray:
    """``mask`` (H, W) bool grown by up to ``steps`` pixels over its own surface: a ``free``
    pixel joins when it is smoothly linked (:func:`smooth_links`) to an 8-neighbour in the
    mask (8 neighbours, since the noise's erosion is by a square kernel)."""
    grown = mask.copy()
    for _ in range(steps):
        add = np.zeros_like(grown)
        for (here, there), link in zip(_SIDES + _DIAGONALS, links, strict=True):
            add[here] |= grown[there] & link
        add &= free & ~grown
        if not add.any():
            break
        grown |= add
    return grown


def drop_depth_edges(
    mask: np.ndarray, depth: np.ndarray, jump: float, depth_margin: float, core: int
) -> np.ndarray:
    """``mask`` (H, W) bool without the pixels across a depth jump from its main piece.

    Neighbouring mask pixels whose depths (H, W, metres) differ by more than ``jump`` are cut
    apart, the farther one dropped. The main piece is the one that covers most of the mask's
    core, the mask eroded by ``core`` pixels (a small object's dilated rim can outnumber its
    own pixels), else the largest. It is kept with every piece at least a quarter its size
    whose median depth is within ``depth_margin`` of it: a mug's inside seen over its rim, an
    object split in two by an occluder in front.
    """
    rows, cols = np.nonzero(mask)
    if len(rows) == 0:
        return mask.copy()
    box = np.s_[rows.min() : rows.max() + 1, cols.min() : cols.max() + 1]
    crop = mask[box]
    z = np.where(crop, depth[box], np.inf)
    far = np.zeros_like(crop)
    with np.errstate(invalid="ignore"):
        for here, there in _SIDES:
            far[here] |= np.isfinite(z[there]) & (z[here] - z[there] > jump)
    pieces, count = ndimage.label(crop & ~far)
    if count == 0:
        return mask.copy()
    sizes = np.bincount(pieces.ravel(), minlength=count + 1)
    sizes[0] = 0
    inner = ndimage.binary_erosion(crop, np.ones((3, 3), dtype=bool), iterations=core)
    in_core = np.bincount(pieces[inner], minlength=count + 1)
    in_core[0] = 0
    main = int(np.argmax(in_core)) if in_core.any() else int(np.argmax(sizes))
    medians = np.asarray(ndimage.median(z, pieces, np.arange(count + 1)))
    keep = (sizes * 4 >= sizes[main]) & (np.abs(medians - medians[main]) <= depth_margin)
    keep[main] = True
    keep[0] = False
    out = np.zeros_like(mask)
    out[box] = keep[pieces]
    return out


def drop_support_rim(
    mask: np.ndarray, points: np.ndarray, height: float, reach: float
) -> np.ndarray:
    """``mask`` (H, W) bool without the rim of the surface the object stands on.

    points: (H, W, 3) world frame of every pixel, z up. Mask pixels within ``height`` of the
    mask's lowest level (its 1 % quantile) are the object's base or the surface around it; the
    base has a point of the body above it within ``reach`` horizontally, the surface does not.
    A mask that is all one level is returned as it is.
    """
    pixels = np.flatnonzero(mask)
    if len(pixels) == 0:
        return mask.copy()
    cloud = points.reshape(-1, 3)[pixels]
    low = cloud[:, 2] < float(np.quantile(cloud[:, 2], 0.01)) + height
    if low.all() or not low.any():
        return mask.copy()
    distance, _ = cKDTree(cloud[~low, :2]).query(cloud[low, :2], distance_upper_bound=reach)
    out = mask.copy()
    out.reshape(-1)[pixels[low][~np.isfinite(distance)]] = False
    return out


def surface_slab(mask: np.ndarray, points: np.ndarray, below: float, above: float) -> np.ndarray:
    """(H, W) bool: the pixels whose height lies in the slab of the surface ``mask`` shows.

    A surface (the table, a shelf board) is a horizontal slab: its top, the most common height
    among its pixels (5 mm bins of points (H, W, 3), world frame, z up), down to ``below`` under
    it for the front edge, and ``above`` over it. A dilated surface mask takes in what stands
    on it and the walls around it, which lie outside the slab.
    """
    heights = points[..., 2][mask]
    if len(heights) == 0:
        return np.zeros_like(mask)
    bins = np.floor(heights / 0.005).astype(np.int64)
    values, counts = np.unique(bins, return_counts=True)
    top = (values[np.argmax(counts)] + 0.5) * 0.005
    z = points[..., 2]
    with np.errstate(invalid="ignore"):
        return (z >= top - below) & (z <= top + above)


def clean_masks(
    masks: Sequence[np.ndarray],
    depth: np.ndarray,
    points: np.ndarray,
    valid: np.ndarray,
    cleaning: MaskCleaning,
    kinds: Sequence[str],
) -> list[np.ndarray]:
    """Every segment's mask (H, W bool) cleaned by its kind, all together, since a pixel another
    mask claims is not free to regrow into.

    kinds: per mask, "object", "surface" or "" (left as it is: a drawer). An object's mask is
    cut (support rim, then depth jumps). A surface's mask, seen at grazing angles that a
    depth-jump cut would shred, keeps its slab (:func:`surface_slab`) less the pixels objects'
    cut masks claim. Either is then regrown, when it looks eroded, into what no other object
    claims, a surface only over its slab's upward faces (its front edge runs on into the
    cabinet's walls, flush with it), and an object is cut again.

    depth: (H, W) metres; points: (H, W, 3) world frame of every pixel; valid: (H, W) bool,
    pixels with a depth.
    """

    normals = surface_normals(points)
    links = smooth_links(depth, normals, cleaning.jump, cleaning.crease)

    def cut(mask: np.ndarray) -> np.ndarray:
        rimless = drop_support_rim(mask & valid, points, cleaning.rim_height, cleaning.rim_reach)
        return drop_depth_edges(rimless, depth, cleaning.jump, cleaning.depth_margin, cleaning.grow)

    first = [
        cut(m) if kind == "object" else m & valid for m, kind in zip(masks, kinds, strict=True)
    ]
    objects = np.sum([m for m, kind in zip(first, kinds, strict=True) if kind == "object"], axis=0)
    out = []
    upward = np.abs(normals[..., 2]) >= math.cos(cleaning.crease)
    for mask, kind in zip(first, kinds, strict=True):
        if kind == "object":
            free = valid & (objects == mask)  # claimed by no other object
            room = free
        elif kind == "surface":
            slab = surface_slab(mask, points, cleaning.slab_below, cleaning.slab_above)
            free = valid & (objects == 0) & slab
            mask = mask & free
            room = free & upward  # not along a front edge into the cabinet's walls
        else:
            out.append(mask)
            continue
        if smooth_outline_fraction(mask, depth, free, cleaning.jump) >= cleaning.smooth_outline:
            mask = grow_along_depth(mask, links, room, cleaning.grow)
            mask = cut(mask) if kind == "object" else mask
        out.append(mask)
    return out
