"""The one way study code is compiled: numba's `njit`, its machine code cached on disk.

The cliff-world comparison takes tens of millions of steps of a few scalar operations
each, too fine-grained for numpy calls to carry (each call costs more than the step it
does), so its update rules, acting helpers and the loop that drives them are compiled
once and cached: only the first run after a change pays for compiling. Compiled
functions are plain Python-callable functions as well, which is how the tests drive
them one step at a time.

numba checks a cached function against its own source file only, not against the
functions it calls (which it inlines), so a cache could outlive an edit elsewhere. The
cache therefore lives in a folder named after the source of every module compiled
here: editing any of them starts a fresh cache.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numba


def _cache_dir() -> Path:
    root = Path(__file__).parent
    sources = sorted(p for p in root.rglob("*.py") if p.name == "jit.py" or "study.jit" in p.read_text())
    digest = hashlib.sha256(numba.__version__.encode())
    for path in sources:
        digest.update(path.read_bytes())
    return root / "__pycache__" / f"numba-{digest.hexdigest()[:16]}"


numba.config.CACHE_DIR = str(_cache_dir())  # read when each function below is decorated

jit = numba.njit(cache=True, error_model="numpy")
"""Decorator for compiled study functions: nopython mode, cached; division by zero gives inf or
nan as in numpy instead of raising (the check would cost more than most of the divisions)."""

inline = numba.njit(cache=True, error_model="numpy", inline="always")
"""Decorator for compiled functions that take a record (a NamedTuple of arrays, such as a
learner or a trainer) and are called every step: a call numba does not inline passes the
record by value and counts a reference for each of its arrays, which costs far more than
the few operations inside; inlined, the record's fields are plain local variables."""
