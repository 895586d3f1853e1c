"""Database work for requests: each transaction (lock, work, commit) in one worker-thread call.

A lock taken in one threadpool call and released in a later one (a session dependency
committing after the route returned) deadlocks once every thread waits for it: the
holder never gets a thread back to commit. So a route awaits `db.run(work, **kwargs)`:
the coroutine waits in the event loop for its turn, then a single thread opens a
session, runs `work(session=..., **kwargs)`, commits and hands back the result.

Turns: at most `slots` transactions are in flight per process (fewer than the pool
holds, so no request thread waits for a connection). Work that can only run one at a
time (every write on SQLite, which has one writer; registrations on any backend, which
decide the balance in turn) goes through a `_Lane`, one transaction after the other,
so no thread sleeps in SQLite's busy handler or holds a connection while queueing for
the assignment lock. Work marked `batch=True` (registrations, answers: they raise a
StudyError only before they write) may share a transaction with others that queued
meanwhile, with a single commit: one fsync then acknowledges many answers. On PostgreSQL
the batchable writes (answers) have a lane too, for that shared commit; a batch takes
its jobs' participants in order (`participant_id`), so two workers' batches lock rows in
the same order and never deadlock. A lane has a connection and a thread of its own
(LANE_CONNECTIONS), not one of the slots: under a crowd hundreds of answers queue for
the slots, and a lane waiting behind them held every registration queued in it
(seconds at 500 at once).
A request that cannot get its turn within `wait_s` answers 503 with Retry-After.
`prepare` (injected: the participants' `prepare_batch`) reads, once per batched transaction, what
its jobs would each look up in turn (on PostgreSQL every lookup is a round trip that the lane waits
for, so a batch of answers paid one per answer before its INSERTs); each job finds its part in
`session.info["prepared"]`.
"""

from __future__ import annotations

import asyncio
import os
from collections.abc import Callable
from contextlib import asynccontextmanager
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any, Literal, TypeVar, get_args

import anyio.to_thread
from anyio import CapacityLimiter
from sqlalchemy import Engine
from sqlalchemy.orm import Session

from server.core.db import make_session_factory, read_only, sqlite_path, utcnow
from server.core.errors import (
    DB_FILE_GONE,
    DB_READ_ONLY,
    OVERLOADED,
    StudyError,
    Unavailable,
)
from server.participants.tables import StudyMeta

Kind = Literal["read", "write", "assign"]
Prepare = Callable[..., list[Any]]
"""`prepare(session=, calls=[job kwargs, ...])` -> one value per call (None: nothing prepared for it)."""
T = TypeVar("T")
BATCH_MAX = 256
"""Most requests one batched transaction serves (it holds the write lock that long)."""
LANE_CONNECTIONS = 2
"""Pooled connections the lanes use beside the slots: a backend has at most two lanes, each running
one transaction at a time."""


class Database:
    """The engine's sessions behind bounded, single-thread transactions (see the module doc)."""

    def __init__(self, engine: Engine, *, slots: int, wait_s: float, prepare: Prepare | None = None):
        self.engine = engine
        self.wait_s = wait_s
        self.prepare = prepare
        self._sessions = {False: make_session_factory(engine), True: make_session_factory(read_only(engine))}
        self._slots = asyncio.Semaphore(slots)
        self._threads = CapacityLimiter(slots)
        sqlite = engine.dialect.name == "sqlite"
        # (kind, batch) -> the lane it queues in, or None: a slot of its own. SQLite: every write in one
        # lane (one writer at a time anyway). PostgreSQL: registrations in one, batchable writes in another.
        if sqlite:
            writer = _Lane(self)
            self._lanes: dict[tuple[str, bool], _Lane | None] = {
                (kind, batch): None if kind == "read" else writer for kind in get_args(Kind) for batch in (False, True)}
        else:
            assigner, batcher = _Lane(self), _Lane(self)
            self._lanes = {(kind, batch): assigner if kind == "assign" else (batcher if kind == "write" and batch else None)
                           for kind in get_args(Kind) for batch in (False, True)}
        self.file = DatabaseFile(sqlite_path(str(engine.url))) if sqlite else None

    async def run(self, work: Callable[..., T], /, *, kind: Kind = "write", batch: bool = False, **kwargs) -> T:
        """`work(session=session, **kwargs)` in one transaction on one thread, once it is our turn."""
        deadline = asyncio.get_running_loop().time() + self.wait_s
        if (lane := self._lanes[kind, batch]) is not None:
            return await lane.submit(_Job(work, kwargs, deadline, batch))
        async with _turn(self._slots, deadline):
            call = partial(self._transaction, work, kind == "read", kwargs)
            return await anyio.to_thread.run_sync(call, limiter=self._threads)

    def _transaction(self, work: Callable[..., T], reading: bool, kwargs: dict) -> T:
        if not reading and self.file is not None:
            self.file.check()
        with self._sessions[reading]() as session, session.begin():
            return work(session=session, **kwargs)

    def _batch(self, jobs: list[_Job]) -> list[tuple[bool, Any]]:
        """Every job in one write transaction: (ok, result or StudyError) per job.

        A job's StudyError (a 409, a refused token) leaves the others unaffected: batched work
        raises them only before it writes (a job that may not is never batched with others).
        Anything else (a lost connection, a lock timeout, a constraint) fails the whole
        transaction, and every job in it answers 503."""
        if self.file is not None:
            self.file.check()
        outcomes = []
        with self._sessions[False]() as session, session.begin():
            prepared = self.prepare(session=session, calls=[job.kwargs for job in jobs]) if self.prepare else [None] * len(jobs)
            for job, ready in zip(jobs, prepared):
                session.info["prepared"] = ready
                try:
                    outcomes.append((True, job.work(session=session, **job.kwargs)))
                except StudyError as exc:
                    if len(jobs) == 1:
                        raise
                    outcomes.append((False, exc))
            session.info.pop("prepared", None)
        return outcomes


@dataclass
class _Job:
    work: Callable[..., Any]
    kwargs: dict
    deadline: float
    batch: bool
    future: asyncio.Future = field(default_factory=lambda: asyncio.get_running_loop().create_future())


class _Lane:
    """One transaction at a time; batchable jobs that queue meanwhile share the next one."""

    def __init__(self, db: Database):
        self.db = db
        self.thread = CapacityLimiter(1)
        self.queue: list[_Job] = []
        self.draining = False
        self.task: asyncio.Task | None = None

    async def submit(self, job: _Job) -> Any:
        self.queue.append(job)
        if not self.draining:
            self.draining = True
            self.task = asyncio.get_running_loop().create_task(self._drain())  # a reference: tasks are weakly held
        return await job.future

    def _next(self) -> list[_Job]:
        """The jobs of the next transaction: one unbatchable job, or a run of batchable ones."""
        now = asyncio.get_running_loop().time()
        while self.queue:
            job = self.queue[0]
            if job.deadline < now or job.future.done():  # waited too long, or the request went away
                self.queue.pop(0)
                _settle(job, False, Unavailable(OVERLOADED))
                continue
            if not job.batch:
                return [self.queue.pop(0)]
            n = 0
            while n < len(self.queue) and n < BATCH_MAX and self.queue[n].batch:
                n += 1
            batch, self.queue = self.queue[:n], self.queue[n:]
            batch.sort(key=lambda j: j.kwargs.get("participant_id") or "")  # stable: one participant's stay in turn
            late = [j for j in batch if j.deadline < now or j.future.done()]
            for j in late:
                _settle(j, False, Unavailable(OVERLOADED))
            batch = [j for j in batch if j not in late]
            if batch:
                return batch
        return []

    async def _drain(self) -> None:
        jobs: list[_Job] = []
        try:
            while jobs := self._next():
                try:
                    outcomes = await anyio.to_thread.run_sync(self.db._batch, jobs, limiter=self.thread)
                except Exception as exc:  # the transaction itself failed: nothing of it was stored
                    outcomes = [(False, exc)] * len(jobs)
                for job, (ok, value) in zip(jobs, outcomes):
                    _settle(job, ok, value)
                jobs = []
        finally:  # normally a no-op; on shutdown nobody is left waiting
            for job in jobs + self.queue:
                _settle(job, False, Unavailable(OVERLOADED))
            self.queue = []
            self.draining = False


def _settle(job: _Job, ok: bool, value: Any) -> None:
    if job.future.done():  # the request went away
        return
    if ok:
        job.future.set_result(value)
    else:
        job.future.set_exception(value)


@asynccontextmanager
async def _turn(lock: asyncio.Semaphore, deadline: float):
    try:
        async with asyncio.timeout_at(deadline):
            await lock.acquire()
    except TimeoutError:
        raise Unavailable(OVERLOADED) from None
    try:
        yield
    finally:
        lock.release()


class DatabaseFile:
    """A SQLite file that must stay the one the server opened: not deleted, replaced or read-only.

    SQLite keeps writing to a deleted file through its open descriptor, so without this
    check answers would be acknowledged into a file that no restart can find.
    """

    def __init__(self, path: Path | None):
        self.path = path
        self.inode = _inode(path) if path is not None else None

    def check(self, *, writable: bool = False) -> None:
        if self.path is None:
            return
        if _inode(self.path) != self.inode:
            raise Unavailable(DB_FILE_GONE)
        if writable:
            files = [self.path, self.path.parent] + [p for p in (Path(f"{self.path}-wal"), Path(f"{self.path}-shm")) if p.exists()]
            if not all(os.access(p, os.W_OK) for p in files):
                raise Unavailable(DB_READ_ONLY)


def _inode(path: Path) -> tuple[int, int] | None:
    try:
        st = path.stat()
    except FileNotFoundError:
        return None
    return st.st_dev, st.st_ino


def heartbeat(*, session: Session) -> str:
    """Write one row: the database answers and accepts writes. The backend's name."""
    session.merge(StudyMeta(key="healthz", value=utcnow().isoformat()))
    session.flush()
    return session.get_bind().dialect.name
