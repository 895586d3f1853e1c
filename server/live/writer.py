"""Group commit for live sessions: one writer per worker stores every driver's batches.

Drivers hand over batches and get a future back; the writer takes whatever has queued
up, stores it in one transaction in a worker thread (one disk sync for many sessions)
and then resolves the futures, so a feedback is acknowledged only once it is on disk.
When a group fails, each batch is retried alone, so one driver that lost its lease
(LeaseLost) does not fail the others.
"""

from __future__ import annotations

import asyncio
import logging

from sqlalchemy.orm import Session, sessionmaker

from server.live import store

log = logging.getLogger("coachlab.live")


class Writer:
    def __init__(self, session_factory: sessionmaker[Session]):
        self.session_factory = session_factory
        self.queue: asyncio.Queue = asyncio.Queue()
        self.task: asyncio.Task | None = None

    def start(self) -> None:
        self.task = asyncio.create_task(self._run(), name="live-writer")

    async def stop(self) -> None:
        """Store what is queued, then stop."""
        if self.task is not None:
            await self.queue.join()
            self.task.cancel()
            self.task = None

    def submit(self, batch: store.Batch) -> asyncio.Future:
        future = asyncio.get_running_loop().create_future()
        self.queue.put_nowait((batch, future))
        return future

    def _store(self, batches: list[store.Batch]) -> None:
        with self.session_factory() as session, session.begin():
            for batch in batches:
                store.write(session=session, batch=batch)

    async def _run(self) -> None:
        while True:
            items = [await self.queue.get()]
            while not self.queue.empty():
                items.append(self.queue.get_nowait())
            try:
                await asyncio.to_thread(self._store, [b for b, _ in items])
                results = [None] * len(items)
            except Exception:
                results = []
                for batch, _ in items:  # alone, so one failure fails one driver
                    try:
                        await asyncio.to_thread(self._store, [batch])
                        results.append(None)
                    except Exception as exc:
                        if not isinstance(exc, (store.LeaseLost, store.OutOfStep)):
                            log.exception("storing live session %s failed", batch.session_id)
                        results.append(exc)
            for (_, future), result in zip(items, results):
                if not future.done():
                    future.set_result(None) if result is None else future.set_exception(result)
                self.queue.task_done()
