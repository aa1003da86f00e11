"""Keep freed memory in the process instead of handing it back to the kernel at every free.

glibc serves every allocation above its mmap threshold (128 KiB, adapting upwards only to 32 MB) from
fresh pages and unmaps them at the free: a training step that builds tensors of 10-45 MB pays for
zero-filled page faults on each of them, every step. Measured here, one thread: a ReLU over a
[8, 14, 1024, 96] float32 tensor took 17.5 ms on fresh pages and 3.8 ms on reused ones; the ``cpu``
preset's occupancy forward + backward went from 141-158 ms to 74-87 ms, at the same peak memory.
The cost: the process keeps its peak heap until it ends, which suits training and nothing short-lived.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import sys

_M_TRIM_THRESHOLD = -1
_M_TOP_PAD = -2
_M_MMAP_MAX = -4
TRIM_THRESHOLD_BYTES = 2**31 - 1   # never shrink the heap back between steps
TOP_PAD_BYTES = 64 * 1024 * 1024   # grow it in large steps

_applied = False


def reuse_freed_memory() -> bool:
    """Tune glibc's allocator for a long-running tensor workload; True if it took effect.

    A no-op (False) off Linux or with another C library; safe to call more than once.
    """
    global _applied
    if _applied:
        return True
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    # No block of its own for any size (glibc still falls back to one where the heap cannot grow).
    settings = ((_M_MMAP_MAX, 0), (_M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES), (_M_TOP_PAD, TOP_PAD_BYTES))
    _applied = all(mallopt(option, value) == 1 for option, value in settings)
    return _applied
