"""Noise models for segmentation masks and depth (paper appendix, "Noisy Segmentation Masks").

Masks are perturbed by erosion or dilation with a square kernel (the paper uses kernel 5 for small
and 10 for large noise). All randomness comes from an explicit ``np.random.Generator``.
"""

from __future__ import annotations

import numpy as np


def _box_count(mask: np.ndarray, kernel: int) -> np.ndarray:
    """Number of true pixels in the kernel×kernel window anchored at each pixel, (H, W) int32.

    The window covers rows/cols ``[i - (k-1)//2, i + k//2]`` (an even kernel leans one pixel right),
    computed with an integral image so the cost does not grow with the kernel.
    """
    h, w = mask.shape
    before, after = (kernel - 1) // 2, kernel // 2
    padded = np.pad(mask.astype(np.int32), ((before + 1, after), (before + 1, after)))
    integral = padded.cumsum(0).cumsum(1)
    return np.asarray(
        integral[kernel:, kernel:][:h, :w]
        - integral[:-kernel, kernel:][:h, :w]
        - integral[kernel:, :-kernel][:h, :w]
        + integral[:-kernel, :-kernel][:h, :w]
    )


def dilate(mask: np.ndarray, kernel: int) -> np.ndarray:
    """Binary dilation of ``mask`` (H, W) bool with a square ``kernel``; (H, W) bool."""
    if kernel <= 1:
        return mask.copy()
    return _box_count(mask, kernel) > 0


def erode(mask: np.ndarray, kernel: int) -> np.ndarray:
    """Binary erosion of ``mask`` (H, W) bool with a square ``kernel`` (outside counts as false)."""
    if kernel <= 1:
        return mask.copy()
    return _box_count(mask, kernel) == kernel * kernel


def perturb_mask(mask: np.ndarray, kernel: int, rng: np.random.Generator) -> np.ndarray:
    """Erode or dilate ``mask`` (H, W) bool, each with probability 1/2; kernel ≤ 1 is a no-op.

    An erosion that would erase the whole segment is replaced by the original mask: the noise
    model degrades masks, it never deletes an object.
    """
    if kernel <= 1:
        return mask.copy()
    if rng.random() < 0.5:
        return dilate(mask, kernel)
    eroded = erode(mask, kernel)
    return eroded if eroded.any() else mask.copy()


def noisy_depth(depth: np.ndarray, std: float, rng: np.random.Generator) -> np.ndarray:
    """``depth`` (H, W) metres plus zero-mean Gaussian noise of ``std`` metres; float32."""
    if std <= 0.0:
        return depth.astype(np.float32, copy=False)
    noise = rng.normal(0.0, std, size=depth.shape).astype(np.float32)
    return np.asarray(depth.astype(np.float32) + noise, dtype=np.float32)
