"""The live runner: this worker's driven sessions, who may drive one, and when each ticks.

One LiveRunner per worker process (the app's lifespan makes it). A socket is checked
in this order: the session exists (else close 4404), the token is the session's (4401; 4403 when
it is someone else's, as `token_refusal`, injected by the app, tells: another study's participant's),
no other connection drives it (4409; a driver still shutting down is waited for), this
worker ticks fewer than COACHLAB_LIVE_MAX_SESSIONS sessions (4503), and the database
lease is ours (a live holder elsewhere is waited out for one lease period, then 4409).
Then the session is recovered from the database and driven (driver.py) until the page
goes. Each driver's ticks sit in a phase slot of their own within the 33.3 ms period,
as far from the others' as possible, so sessions take turns instead of all waking at once.
"""

from __future__ import annotations

import asyncio
import logging
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from starlette.websockets import WebSocket

from server.live import store
from server.live.driver import LEASE_SECONDS, PERIOD, Driver
from server.live.messages import (
    BAD_TOKEN,
    DATABASE_UNAVAILABLE,
    DRIVEN,
    FORBIDDEN,
    FULL,
    SHUTTING_DOWN,
    UNKNOWN_SESSION,
    Close,
)
from server.live.watch import LocalBus
from server.live.writer import Writer

log = logging.getLogger("coachlab.live")


@dataclass
class Stats:
    """What the benchmark reads: tick lateness, frames, bytes, CPU, since the last reset."""

    lateness: deque = field(default_factory=lambda: deque(maxlen=500_000))
    skipped: int = 0
    frames: int = 0
    dropped: int = 0
    bytes: int = 0
    since: float = field(default_factory=time.monotonic)
    cpu: float = field(default_factory=time.process_time)

    def summary(self, worker: str, sessions: int) -> dict:
        late = np.asarray(self.lateness) * 1000 if self.lateness else np.zeros(1)
        return {"worker": worker, "sessions": sessions, "seconds": round(time.monotonic() - self.since, 3),
                "ticks": len(self.lateness), "skipped": self.skipped, "frames": self.frames, "dropped": self.dropped,
                "bytes": self.bytes, "cpu_seconds": round(time.process_time() - self.cpu, 3),
                "lateness_ms": {"p50": round(float(np.percentile(late, 50)), 3),
                                "p99": round(float(np.percentile(late, 99)), 3), "max": round(float(late.max()), 3)}}


class LiveRunner:
    def __init__(self, session_factory, max_sessions: int, watch: LocalBus | None = None, token_refusal=None,
                 on_released=None):
        self.session_factory = session_factory
        self.token_refusal = token_refusal
        self.on_released = on_released
        """on_released(session_id): this worker stopped driving the session and stored its last batch (the
        app makes its replay timeline then)."""
        """token_refusal(session=, session_id=, token=) -> why the token, not this session's, is someone
        else's (closed 4403 with it), or None: no one's (4401)."""
        self.max_sessions = max_sessions
        self.watch = watch if watch is not None else LocalBus()
        """Where the drivers publish to the sessions' watchers (server/live/watch.py)."""
        self.owner = store.worker_name()
        self.writer = Writer(session_factory)
        self.drivers: dict[str, Driver] = {}
        self.slots: dict[str, int] = {}
        self.stats = Stats()
        self.epoch = 0.0

    async def start(self) -> None:
        self.epoch = time.monotonic()
        self.writer.start()

    async def stop(self) -> None:
        """Stop every driver (each stores its last batch and a checkpoint), then the writer."""
        drivers = list(self.drivers.values())
        for driver in drivers:
            driver.stop(SHUTTING_DOWN)
        for driver in drivers:
            await driver.done.wait()
        await self.writer.stop()

    def reset_stats(self) -> None:
        self.stats = Stats()

    def status(self, session_id: str) -> dict | None:
        """The API's view of a session this worker drives (fresher than the database's)."""
        driver = self.drivers.get(session_id)
        live = driver.live if driver is not None else None
        if live is None:
            return None
        return {"session_id": session_id, "algorithm": live.algorithm, "step": live.step, "t": round(live.t, 3),
                "paused": live.paused, "mode": live.mode,
                "feedback": {"+1": live.counts[1.0], "+4": live.counts[4.0], "-1": live.counts[-1.0]}}

    def _read(self, fn, **kw):
        with self.session_factory() as session, session.begin():
            return fn(session=session, **kw)

    def _first_deadline(self, session_id: str) -> float:
        """Start of the new driver's clock: the free phase slot farthest from the slots in use."""
        used = set(self.slots.values())
        free = [s for s in range(self.max_sessions) if s not in used] or list(range(self.max_sessions))
        n = self.max_sessions

        def gap(s: int) -> int:
            return min((min((s - u) % n, (u - s) % n) for u in used), default=n)
        slot = max(free, key=gap)
        self.slots[session_id] = slot
        phase = self.epoch + slot * PERIOD / n
        now = time.monotonic()
        return phase + np.ceil((now - phase) / PERIOD) * PERIOD

    async def serve(self, ws: WebSocket, session_id: str, token: str | None) -> None:
        """The whole life of one live socket (see the module docstring)."""
        await ws.accept()
        row = await asyncio.to_thread(self._read, store.find, session_id=session_id)
        if row is None:
            return await ws.close(*UNKNOWN_SESSION)
        if not store.token_matches(row, token):
            whose = None
            if token and self.token_refusal is not None:
                whose = await asyncio.to_thread(self._read, self.token_refusal, session_id=session_id, token=token)
            return await ws.close(*(Close(FORBIDDEN, whose) if whose else BAD_TOKEN))
        while (existing := self.drivers.get(session_id)) is not None:
            if not existing.closing:
                return await ws.close(*DRIVEN)
            await existing.done.wait()  # a reload: the old socket is still storing its last batch
        if sum(not d.closing for d in self.drivers.values()) >= self.max_sessions:  # the closing ones no longer tick
            return await ws.close(*FULL)
        driver = self.drivers[session_id] = Driver(self, ws, session_id)
        try:
            if not await self._take_lease(session_id):
                return await ws.close(*DRIVEN)
            try:
                live, seq, mismatch = await asyncio.to_thread(self._recover, session_id)
            except Exception:
                log.exception("live session %s: recovery failed", session_id)
                return await ws.close(*DATABASE_UNAVAILABLE)
            if mismatch is not None:
                log.warning("live session %s: replay disagrees with its log at %s", session_id, mismatch)
            await driver.run(live, seq, self._first_deadline(session_id))
            if self.on_released is not None:
                self.on_released(session_id)
        finally:
            self.slots.pop(session_id, None)
            if self.drivers.get(session_id) is driver:
                del self.drivers[session_id]
            driver.done.set()

    async def _take_lease(self, session_id: str) -> bool:
        """Our lease on the session; a live holder elsewhere is waited out (at most one lease period)."""
        deadline = time.monotonic() + LEASE_SECONDS + 1.0
        while True:
            holder = await asyncio.to_thread(self._read, store.take_lease, session_id=session_id,
                                             owner=self.owner, seconds=LEASE_SECONDS)
            if holder is None:
                return True
            if time.monotonic() > deadline:
                return False
            await asyncio.sleep(0.25)

    def _recover(self, session_id: str):
        with self.session_factory() as session, session.begin():
            row = store.find(session=session, session_id=session_id)
            return store.recover(session=session, row=row)
