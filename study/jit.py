"""The one way study code is compiled: numba's `njit`, its machine code cached on disk.

The cliff-world comparison takes tens of millions of steps of a few scalar operations
each, too fine-grained for numpy calls to carry (each costs more than the step it does),
so its loop is compiled. Compiling takes seconds, so the machine code is cached, in
study/__pycache__/numba-<digest>/ (numba's user cache folder where that is read-only, as
in an installed package; NUMBA_CACHE_DIR, if set, is used instead). numba checks a cached
function against its own source file only, not against the compiled functions it calls,
so a cache could outlive an edit of those: the digest covers the source of every module
compiled here, and editing any of them starts a fresh cache.

Compiled functions stay plain Python-callable functions and release the GIL, so the
pairs of a comparison can run in threads.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba


def _cache_dir() -> Path:
    root = Path(__file__).parent
    sources = sorted(p for p in root.rglob("*.py") if p.name == "jit.py" or "from study.jit import" in p.read_text())
    digest = hashlib.sha256(numba.__version__.encode())
    for path in sources:
        digest.update(path.read_bytes())
    return root / "__pycache__" / f"numba-{digest.hexdigest()[:16]}"


if not os.environ.get("NUMBA_CACHE_DIR"):
    numba.config.CACHE_DIR = str(_cache_dir())  # read when each compiled function is decorated

jit = numba.njit(cache=True, nogil=True, error_model="numpy")
"""Decorator for compiled study functions: nopython mode, cached, without the GIL; division by
zero gives inf or nan as in numpy instead of raising (the check would cost more than the division)."""

jit_inline = numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
"""As `jit`, for a small function that other compiled code calls in its inner loop (an update
rule, one state's softmax): numba copies its body into each compiled caller instead of calling
it, which a loop of a few scalar operations per step would notice (docs/notebook/cliff.md)."""
