# Type stubs for the C inference kernels in _kernels.c, which documents them.
from typing import Any

def smallest(keys: Any, n: int, k: int, out: Any) -> None:
    """Per row of n int32 keys (buffer), the int64 indices of the k smallest in ascending
    (key, index) order, written to out (writable buffer of rows x k int64)."""

def grouped_conv(
    points: Any,
    centres: Any,
    neighbours: Any,
    weights: Any,
    out: Any,
    batch: int,
    n: int,
    s: int,
    k: int,
    channels: int,
) -> None:
    """PointConv's convolution over gathered neighbours, written to out (B, s, 16, C)."""
