"""Where a sweep's independent runs execute: this machine's process pool, or a Dask cluster (`--cluster ADDRESS`).

`runner(cluster, workers, jobs)` is a context manager with one method, `map(fn, items)`, which
returns `[fn(item) for item in items]` in order. Without a cluster it is a local
ProcessPoolExecutor of at most `workers` processes; with one it is a client of the Dask
distributed scheduler at ADDRESS (e.g. ``tcp://10.0.0.5:8786``, started with ``dask scheduler``
and ``dask worker ADDRESS`` on each machine, all with this package installed). Each run
depends only on its arguments (every seed is in them), so the results are the same,
bit for bit, wherever it runs; only wall-clock figures differ.

Why Dask's distributed scheduler rather than Ray: it runs plain Python callables with
their pickled arguments and needs nothing of the code but importability on the workers;
it is a pure-Python wheel (Ray brings a large native runtime, its own object store and
raylet processes per node, heavy for a 2-core machine); and its LocalCluster of separate
worker processes makes the equality test a few lines.
"""

from __future__ import annotations

import os
import socket
from concurrent.futures import ProcessPoolExecutor
from urllib.parse import urlsplit

__all__ = ["runner", "ClusterRunner", "ClusterError"]


class ClusterError(RuntimeError):
    """The cluster could not be reached or is not usable; str() says why in one line."""


class ClusterRunner:
    """A Dask client as a `map` that keeps the items' order; the client closes with the context."""

    def __init__(self, address: str, timeout: float = 10.0):
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover - the cluster extra is not installed
            raise ClusterError("--cluster needs Dask's distributed scheduler: pip install 'coachlab[cluster]'") from None
        refused = _refused(address)
        if refused is not None:  # Dask's client would retry a closed port until its timeout
            raise ClusterError(f"cannot reach the Dask scheduler at {address}: {refused}")
        try:
            self.client = Client(address, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ClusterError(f"cannot reach the Dask scheduler at {address}: {exc}") from None

    def map(self, fn, items) -> list:
        items = list(items)
        if not items:
            return []
        futures = self.client.map(fn, items, pure=False)  # pure=False: two equal items are two runs
        return self.client.gather(futures)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.client.close()
        return False


def _refused(address: str) -> str | None:
    """Why nothing answers at a tcp:// address at once (connection refused, no such host), or None: it may be
    a scheduler (or another protocol, which Dask's client then judges)."""
    parts = urlsplit(address if "://" in address else f"tcp://{address}")
    if parts.scheme != "tcp" or parts.hostname is None:
        return None
    try:
        port = parts.port or 8786
        with socket.create_connection((parts.hostname, port), timeout=2.0):
            return None
    except (ConnectionRefusedError, socket.gaierror) as exc:
        return str(exc)
    except (OSError, ValueError):
        return None  # slow or odd: left to Dask's own timeout and message


class _LocalRunner:
    def __init__(self, workers: int, jobs: int):
        self.pool = ProcessPoolExecutor(max_workers=max(1, min(workers, max(jobs, 1), os.cpu_count() or 1)))

    def map(self, fn, items) -> list:
        return list(self.pool.map(fn, items))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.pool.shutdown()
        return False


def runner(cluster: str | None = None, workers: int = 2, jobs: int = 1):
    """The local process pool (cluster None) or a client of the Dask scheduler at `cluster`."""
    return ClusterRunner(cluster) if cluster else _LocalRunner(workers, jobs)
