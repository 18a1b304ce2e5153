"""Giving freed heap memory back to the operating system while a recording runs.

Every chunk the writer thread finishes churns a few buffers of about the chunk size (the chunk
builder's, the zstd output, the record builder's). glibc keeps such freed blocks in the thread's
arena, and with the solver allocating on the main thread meanwhile, the arena's top is rarely
free, so the process RSS crept up in 0.25-1 MiB steps: about 0.8 MiB per recorded hour at
50 Hz, 100 elements (``bench/bench_soak.py``), on top of the chunk index. ``malloc_trim(0)``
returns those free pages (it walks every arena; ctypes releases the GIL meanwhile). Elsewhere
than glibc it is a no-op.
"""

from __future__ import annotations

import ctypes
import ctypes.util

__all__ = ["trim_heap"]


def _malloc_trim():
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        function = libc.malloc_trim
    except (OSError, AttributeError):
        return None
    function.argtypes = [ctypes.c_size_t]
    function.restype = ctypes.c_int
    return function


_TRIM = _malloc_trim()


def trim_heap() -> bool:
    """Return free heap pages to the operating system (glibc ``malloc_trim(0)``); True if
    anything was released, False otherwise or where it is not available."""
    return bool(_TRIM(0)) if _TRIM is not None else False
