"""Perception: back-projection, FPS, resampling, empty segments, mask noise."""

from __future__ import annotations

import numpy as np
import pytest

from p2p_tamp.perception.camera import PinholeIntrinsics, backproject, pixel_rays
from p2p_tamp.perception.clouds import EmptySegmentError, sample_points, segment_clouds
from p2p_tamp.perception.noise import dilate, erode, perturb_mask

INTR = PinholeIntrinsics(64, 48, 50.0, 50.0, 31.5, 23.5)


def _camera_looking_down(height: float) -> np.ndarray:
    """world_from_camera for a camera at (0, 0, height) looking along −z (x right, y down)."""
    pose = np.eye(4)
    pose[:3, :3] = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
    pose[:3, 3] = (0.0, 0.0, height)
    return pose


def test_backprojection_of_a_plane_gives_exact_world_points() -> None:
    depth = np.full((48, 64), 2.0, dtype=np.float32)
    pose = _camera_looking_down(2.0)
    pts = backproject(depth, np.arange(48 * 64), INTR, pose).reshape(48, 64, 3)
    assert pts.dtype == np.float32
    np.testing.assert_allclose(pts[..., 2], 0.0, atol=1e-6)  # the floor z = 0
    # Pixel (u, v) = (41.5 → col 41, row 23.5 ± 0) : x = (u - cx) / fx * z.
    np.testing.assert_allclose(pts[23, 41, 0], (41 - 31.5) / 50.0 * 2.0, rtol=1e-6)
    # Image rows go down = camera +y = world −y for this camera.
    np.testing.assert_allclose(pts[0, 31, 1], (23.5 - 0) / 50.0 * 2.0, rtol=1e-6)


def test_pixel_rays_are_cached_and_read_only() -> None:
    assert pixel_rays(INTR) is pixel_rays(INTR)
    assert not pixel_rays(INTR).flags.writeable


def _two_object_image() -> tuple[np.ndarray, np.ndarray]:
    depth = np.full((48, 64), 1.5, dtype=np.float32)
    seg = np.full((48, 64), -1, dtype=np.int32)
    seg[5:35, 5:40] = 0  # 1050 pixels
    seg[40:42, 50:55] = 1  # 10 pixels
    depth[40:42, 50:55] = 1.0
    return depth, seg


def test_segment_clouds_shapes_fps_and_resampling() -> None:
    depth, seg = _two_object_image()
    rng = np.random.default_rng(0)
    clouds = segment_clouds(depth, seg, INTR, _camera_looking_down(1.5), ("a", "b"), rng)
    assert clouds.points.shape == (2, 128, 3) and clouds.points.dtype == np.float32
    assert clouds.visible_pixels.tolist() == [1050, 10]
    assert clouds.valid.all()
    # FPS on the big segment: 128 distinct points, spread over the segment's full extent.
    big = clouds.cloud("a")
    assert len(np.unique(big, axis=0)) == 128
    all_big = backproject(
        depth, np.flatnonzero(seg.reshape(-1) == 0), INTR, _camera_looking_down(1.5)
    )
    assert np.ptp(big[:, 0]) > 0.9 * np.ptp(all_big[:, 0])
    # The 10-pixel segment is resampled with replacement and keeps every visible point.
    small = clouds.cloud("b")
    assert len(np.unique(small, axis=0)) == 10
    np.testing.assert_allclose(small[:, 2], 0.5, atol=1e-6)  # depth 1.0 from height 1.5


def test_sample_points_is_deterministic_per_seed() -> None:
    pts = np.random.default_rng(1).random((500, 3)).astype(np.float32)
    a = sample_points(pts, 128, np.random.default_rng(7))
    b = sample_points(pts, 128, np.random.default_rng(7))
    np.testing.assert_array_equal(a, b)


def test_empty_segment_raises_or_is_flagged() -> None:
    depth, seg = _two_object_image()
    pose = _camera_looking_down(1.5)
    with pytest.raises(EmptySegmentError, match="'c'"):
        segment_clouds(depth, seg, INTR, pose, ("a", "b", "c"), np.random.default_rng(0))
    clouds = segment_clouds(
        depth, seg, INTR, pose, ("a", "b", "c"), np.random.default_rng(0), on_empty="flag"
    )
    assert clouds.valid.tolist() == [True, True, False]
    assert not clouds.points[2].any()


def test_far_background_pixels_are_not_points() -> None:
    depth, seg = _two_object_image()
    depth[5:35, 5:20] = 100.0  # background seen through a mask
    clouds = segment_clouds(
        depth, seg, INTR, _camera_looking_down(1.5), ("a", "b"), np.random.default_rng(0)
    )
    assert clouds.visible_pixels[0] == 1050 - 30 * 15


def test_erosion_and_dilation_with_kernel_5() -> None:
    mask = np.zeros((30, 30), dtype=bool)
    mask[10:20, 10:20] = True
    assert erode(mask, 5).sum() == 6 * 6
    assert dilate(mask, 5).sum() == 14 * 14
    assert dilate(mask, 10).sum() == 19 * 19
    single = np.zeros((30, 30), dtype=bool)
    single[15, 15] = True
    # Eroding a tiny segment away would delete the object: the mask is kept instead.
    rng = np.random.default_rng(0)
    for _ in range(10):
        assert perturb_mask(single, 5, rng).any()


def test_mask_noise_changes_the_cloud_but_keeps_every_object() -> None:
    depth, seg = _two_object_image()
    pose = _camera_looking_down(1.5)
    exact = segment_clouds(depth, seg, INTR, pose, ("a", "b"), np.random.default_rng(0))
    noisy = segment_clouds(
        depth, seg, INTR, pose, ("a", "b"), np.random.default_rng(0), mask_kernel=10
    )
    assert noisy.valid.all()
    assert noisy.visible_pixels[0] != exact.visible_pixels[0]


def test_depth_noise_perturbs_points() -> None:
    depth, seg = _two_object_image()
    pose = _camera_looking_down(1.5)
    noisy = segment_clouds(
        depth, seg, INTR, pose, ("a", "b"), np.random.default_rng(0), depth_noise_std=0.01
    )
    assert 0.001 < np.std(noisy.cloud("a")[:, 2]) < 0.03


def test_mask_noise_does_not_erode_an_object_below_the_points_a_segment_needs() -> None:
    """An 11 × 11 segment eroded by a 10-pixel kernel keeps 4 pixels: with a segment needing 5
    the object would vanish, so the erosion is undone and it keeps all 121."""
    depth = np.full((48, 64), 1.5, dtype=np.float32)
    seg = np.full((48, 64), -1, dtype=np.int64)
    seg[10:21, 10:21] = 0
    pose = _camera_looking_down(1.5)
    assert erode(seg == 0, 10).sum() == 4
    kept = {
        segment_clouds(
            depth, seg, INTR, pose, ("a",), np.random.default_rng(s), mask_kernel=10, min_points=5
        ).visible_pixels[0]
        for s in range(8)
    }
    assert kept == {121, dilate(seg == 0, 10).sum()}  # undone erosions, and dilations
