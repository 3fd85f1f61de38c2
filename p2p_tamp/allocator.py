"""Keep freed heap memory in the process instead of returning it to the OS (glibc malloc).

PyTorch's CPU tensors come straight from malloc. With glibc's defaults a freed block above the
(adaptive) mmap threshold is unmapped, and a free top of the heap above the trim threshold is
handed back to the OS. The PointConv encoder frees tens of MB of intermediates after every chunk
of clouds, so the next chunk page-faults much of it in again. One pass over 512 clouds in
chunks of 32 took 45,562 minor page faults and 84–113 ms of system time with the defaults, and
a few hundred at most with `keep_freed_memory` (`p2p bench encoder` reports the faults per pass).

The price is that the process's resident memory stays near its peak. The CLI calls this once per
command; library users opt in by calling it themselves.
"""

from __future__ import annotations

import ctypes
import sys
from typing import Final

# glibc <malloc.h> mallopt parameters.
_M_TRIM_THRESHOLD: Final = -1
_M_MMAP_THRESHOLD: Final = -3
#: Free memory at the top of the heap is kept up to this size.
TRIM_THRESHOLD: Final = 1 << 30
#: Blocks up to this size come from the heap, not from their own mmap; 32 MiB is the largest
#: value glibc documents for 64-bit systems, above any single tensor the encoder allocates.
MMAP_THRESHOLD: Final = 32 << 20


def keep_freed_memory() -> bool:
    """Raise glibc malloc's trim and mmap thresholds for this process (idempotent).

    Returns True where they were set, False where the C library is not glibc (macOS, musl).
    """
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None)  # the C library this process already uses
    except OSError:
        return False
    if not hasattr(libc, "gnu_get_libc_version"):
        return False
    mallopt = libc.mallopt
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    mallopt.restype = ctypes.c_int
    trimmed = mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD) == 1
    return mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD) == 1 and trimmed
