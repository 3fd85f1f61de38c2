"""Mask cleaning: regrowing eroded masks, cutting dilated ones at depth jumps, the support rim."""

from __future__ import annotations

import numpy as np
import pytest

from p2p_tamp.perception.cleaning import (
    MaskCleaning,
    clean_masks,
    drop_depth_edges,
    drop_support_rim,
    grow_along_depth,
    smooth_links,
    smooth_outline_fraction,
    surface_normals,
)
from p2p_tamp.perception.noise import dilate, erode

CLEAN = MaskCleaning()


def _block_on_wall() -> tuple[np.ndarray, np.ndarray]:
    """A 20 × 20 object at depth 1.0 m in front of a wall at 1.5 m: (depth, exact mask)."""
    depth = np.full((60, 60), 1.5)
    mask = np.zeros((60, 60), dtype=bool)
    mask[20:40, 20:40] = True
    depth[mask] = 1.0
    return depth, mask


def _points(depth: np.ndarray) -> np.ndarray:
    """(H, W, 3) points of a depth image: 1 cm pixels, depth as z."""
    rows, cols = np.indices(depth.shape) * 0.01
    return np.stack([cols, rows, depth], axis=-1)


def test_a_dilated_rim_on_the_wall_behind_is_cut_off() -> None:
    depth, exact = _block_on_wall()
    dilated = dilate(exact, 10)
    assert dilated.sum() > exact.sum() * 1.4
    np.testing.assert_array_equal(drop_depth_edges(dilated, depth, 0.03, 0.1, 5), exact)


def test_an_object_split_by_an_occluder_keeps_both_parts_but_not_a_far_piece() -> None:
    depth = np.full((40, 60), 2.0)
    mask = np.zeros((40, 60), dtype=bool)
    mask[10:20, 5:20] = mask[10:20, 30:45] = True  # two halves at 1.00 and 1.02 m
    depth[10:20, 5:20], depth[10:20, 30:45] = 1.0, 1.02
    behind = mask.copy()
    behind[25:32, 5:20] = True  # a large enough piece, but 1 m behind
    kept = drop_depth_edges(behind, depth, 0.03, 0.1, 5)
    np.testing.assert_array_equal(kept, mask)


def test_an_eroded_mask_is_regrown_over_its_surface_and_stops_at_the_jump() -> None:
    depth, exact = _block_on_wall()
    eroded = erode(exact, 10)
    free = ~eroded
    assert smooth_outline_fraction(eroded, depth, free, 0.03) == 1.0
    assert smooth_outline_fraction(exact, depth, ~exact, 0.03) == 0.0
    links = smooth_links(depth, surface_normals(_points(depth)), 0.03, CLEAN.crease)
    grown = grow_along_depth(eroded, links, free, 5)
    np.testing.assert_array_equal(grown, exact)
    # Three steps grow three pixels on each side, no further.
    assert grow_along_depth(eroded, links, free, 3).sum() == 17**2


def test_clean_masks_regrows_only_masks_that_look_eroded() -> None:
    depth, exact = _block_on_wall()
    valid = np.ones_like(exact)
    points = _points(depth)
    eroded = erode(exact, 10)
    cleaned = clean_masks([eroded], depth, points, valid, CLEAN, ["object"])[0]
    np.testing.assert_array_equal(cleaned, exact)
    np.testing.assert_array_equal(
        clean_masks([exact], depth, points, valid, CLEAN, ["object"])[0], exact
    )
    # Pixels another mask claims are not free to regrow into.
    other = np.zeros_like(exact)
    other[20:40, 35:40] = True
    mine = clean_masks([eroded, other], depth, points, valid, CLEAN, ["object", "object"])[0]
    assert not (mine & other).any() and mine.sum() < exact.sum()


def test_the_table_around_a_base_is_dropped_and_the_base_kept() -> None:
    side = np.linspace(-0.04, 0.04, 9)
    x, z = np.meshgrid(side, np.linspace(0.0, 0.08, 17))
    front = np.stack([x.ravel(), np.full(x.size, -0.04), z.ravel()], axis=1)  # a box's face
    ring = np.stack([np.linspace(-0.1, 0.1, 21), np.full(21, -0.07), np.zeros(21)], axis=1)
    points = np.concatenate([front, ring])[None]  # a (1, N, 3) "image" of the two
    mask = np.ones(points.shape[:2], dtype=bool)
    kept = drop_support_rim(mask, points, 0.006, 0.005)[0]
    assert kept[: len(front)].all() and not kept[len(front) :].any()


def test_regrowth_stops_at_a_crease() -> None:
    """A floor (z = 0) meeting a wall (x = 0.3): depth is continuous across the corner, the
    normals turn by 90°, so a mask on the floor regrows up to the corner and no further."""
    x = np.linspace(0.0, 0.59, 60)
    xx, yy = np.meshgrid(x, np.linspace(0.0, 0.39, 40))
    zz = np.clip(xx - 0.3, 0.0, None)  # the wall rises along x beyond the corner
    points = np.stack([np.minimum(xx, 0.3), yy, zz], axis=-1)
    depth = 1.0 + xx  # smooth, no jump anywhere
    floor = xx < 0.3
    eroded = floor & (xx < 0.25)
    links = smooth_links(depth, surface_normals(points), 0.03, CLEAN.crease)
    grown = grow_along_depth(eroded, links, ~eroded, 10)
    assert grown[5:-5, 25:30].all() and not grown[5:-5, 32:].any()


@pytest.mark.parametrize(
    ("field", "value"),
    [("jump", 0.0), ("smooth_outline", 1.5), ("grow", -1), ("rim_reach", -0.1), ("crease", 0.0)],
)
def test_bad_settings_name_the_field(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=field):
        MaskCleaning(**{field: value})
