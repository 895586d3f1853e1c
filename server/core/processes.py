"""The app's own process pools (the replays' timelines, the robot study's jobs): forkserver where the platform
has one, and workers that end with the app's process.

A pool's workers are children of the forkserver, not of the app, so nothing tells them when the app is
SIGKILLed: each would wait on its queue for ever, holding its memory (a replay's worker holds the robot's
physics and camera). So each worker watches the process that made the pool, once a second, and exits when
it is gone.
"""

from __future__ import annotations

import multiprocessing
import os
import threading
import time
from concurrent.futures import ProcessPoolExecutor

WATCH_S = 1.0


def worker_pool(workers: int, *, nice: int = 0) -> ProcessPoolExecutor:
    """`workers` processes that lower their priority by `nice` and end when this process is gone."""
    context = multiprocessing.get_context("forkserver" if "forkserver" in multiprocessing.get_all_start_methods()
                                          else "spawn")
    return ProcessPoolExecutor(workers, mp_context=context, initializer=_start, initargs=(os.getpid(), nice))


def _start(parent: int, nice: int) -> None:
    if nice:
        os.nice(nice)
    threading.Thread(target=_watch, args=(parent,), name="coachlab-parent-watch", daemon=True).start()


def _watch(parent: int) -> None:
    while True:
        time.sleep(WATCH_S)
        try:
            os.kill(parent, 0)
        except (ProcessLookupError, PermissionError):  # gone (PermissionError: its pid is another user's now)
            os._exit(0)
