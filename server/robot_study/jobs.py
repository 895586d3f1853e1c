"""Testing participants' robots and measuring their training curves, off the live sessions' clock.

Both are pure computation (greedy rollouts with the camera, replays of a session's log),
so they run in a small process pool of their own (COACHLAB_ROBOT_WORKERS processes per
server worker) and never hold the interpreter that ticks live sessions at 30 Hz. A
participant's job is a chain of pool tasks, each short: recover the trained learner, then
one test episode at a time (each stored as it comes, so the page can replay it while the
next is computed), then the learners along the training and one probe-set score per
point of the curve. Test tasks go before curve tasks: a participant watching waits for
the first, nobody for the second.

Everything is idempotent and stored as it is done: a job that dies with its server is
started again (at start-up, and whenever a participant asks for their test) and goes on
from what is stored; two workers that both compute an episode store the same one once.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import logging
from concurrent.futures import ProcessPoolExecutor

from sqlalchemy.exc import IntegrityError

from server.core.processes import worker_pool
from server.participants.tables import Participant
from server.robot_study import service
from server.studies.service import StudyProtocols
from server.studies.tables import Study
from study.robot.turtlebot import DT

__all__ = ["RobotJobs", "trained_learner", "learners_along", "test_episode", "probe_share"]

log = logging.getLogger("coachlab.robot")

TEST, CURVE = 0, 1  # priorities

_engines: dict = {}


def _session_factory(database_url: str):
    """In a pool process: one engine per database, made on first use."""
    if database_url not in _engines:
        from server.core.db import make_engine, make_session_factory, read_only

        _engines[database_url] = make_session_factory(read_only(make_engine(database_url)))
    return _engines[database_url]


def trained_learner(database_url: str, session_id: str):
    """The learner at the training session's stored end: its checkpoint plus the log after it."""
    from server.live import store

    with _session_factory(database_url)() as session, session.begin():
        row = store.find(session=session, session_id=session_id)
        live, _, mismatch = store.recover(session=session, row=row)
    if mismatch is not None:
        log.warning("robot study: live session %s replays with a mismatch at %s", session_id, mismatch)
    return live.agent


def learners_along(database_url: str, session_id: str, steps: list[int]):
    """The learner at each of `steps`, replayed from the session's seed: (learners, mismatch text or None)."""
    from server.live import store
    from study.robot_study.evaluation import learners_at

    with _session_factory(database_url)() as session, session.begin():
        row = store.find(session=session, session_id=session_id)
        events, actions = store.stored_log(session=session, row=row)
        live = store.build(row)
    learners, mismatch = learners_at(live, events, actions, steps)
    return learners, None if mismatch is None else str(mismatch)


def test_episode(agent, behavior: str, k: int, seed: int):
    from study.robot_study.evaluation import watched_episode

    return watched_episode(agent, behavior, k, seed)


def probe_share(agent, behavior: str, episodes: int, seed: int) -> float:
    from study.robot_study.evaluation import success_share

    return success_share(agent, behavior, episodes, seed)


class RobotJobs:
    """This worker's test and curve jobs (see the module docstring)."""

    def __init__(self, session_factory, database_url: str, studies: StudyProtocols, workers: int):
        self.session_factory, self.database_url, self.studies = session_factory, database_url, studies
        self.workers = workers
        self.pool: ProcessPoolExecutor | None = None
        self.queue: asyncio.PriorityQueue | None = None
        self.running: dict[str, asyncio.Task] = {}
        self.consumers: list[asyncio.Task] = []
        self.order = itertools.count()
        self.loop: asyncio.AbstractEventLoop | None = None

    async def start(self) -> None:
        self.loop = asyncio.get_running_loop()
        self.queue = asyncio.PriorityQueue()
        self.consumers = [asyncio.create_task(self._consume()) for _ in range(self.workers)]
        unfinished = await asyncio.to_thread(self._read, service.unfinished_jobs)
        for participant_id in unfinished:
            self._kick(participant_id)

    async def stop(self) -> None:
        for task in [*self.running.values(), *self.consumers]:
            task.cancel()
        await asyncio.gather(*self.running.values(), *self.consumers, return_exceptions=True)
        if self.pool is not None:
            self.pool.shutdown(wait=False, cancel_futures=True)

    def kick(self, participant_id: str) -> None:
        """Make sure the participant's test (and then curve) is being computed; safe from any thread."""
        self.loop.call_soon_threadsafe(self._kick, participant_id)

    def busy(self, participant_id: str) -> bool:
        return participant_id in self.running

    def _kick(self, participant_id: str) -> None:
        if participant_id not in self.running:
            task = self.loop.create_task(self._job(participant_id))
            self.running[participant_id] = task
            task.add_done_callback(lambda _: self.running.pop(participant_id, None))

    def _protocol_of(self, *, session, participant_id: str):
        """The protocol of the participant's robot study (each study has its own seeds, curve and questionnaire)."""
        return self.studies.served(session.get(Study, session.get(Participant, participant_id).study)).protocol

    def _read(self, fn, **kw):
        with self.session_factory() as session, session.begin():
            return fn(session=session, **kw)

    async def _run(self, priority: int, fn, *args):
        future = self.loop.create_future()
        await self.queue.put((priority, next(self.order), fn, args, future))
        return await future

    async def _consume(self) -> None:
        while True:
            _, _, fn, args, future = await self.queue.get()
            if future.cancelled():
                continue
            try:
                if self.pool is None:
                    self.pool = worker_pool(self.workers)
                result = await self.loop.run_in_executor(self.pool, fn, *args)
            except Exception as exc:  # noqa: BLE001  the job's own error goes to the job
                if not future.done():
                    future.set_exception(exc)
            else:
                if not future.done():
                    future.set_result(result)

    async def _job(self, participant_id: str) -> None:
        try:
            p = await asyncio.to_thread(self._read, self._protocol_of, participant_id=participant_id)
            todo = await asyncio.to_thread(self._read, service.job_todo, participant_id=participant_id,
                                           curve_every=p.curve_steps)
            if todo is None:
                return
            if todo.missing:
                agent = await self._run(TEST, trained_learner, self.database_url, todo.session_id)
                for k in todo.missing:
                    episode = await self._run(TEST, test_episode, agent, todo.behavior, k, p.test_seed)
                    with contextlib.suppress(IntegrityError):  # another worker stored the same episode first
                        await asyncio.to_thread(self._read, service.store_episode, participant_id=participant_id,
                                                episode=episode)
                await asyncio.to_thread(self._read, service.finish_test, participant_id=participant_id,
                                        questionnaire=p.texts.questionnaire is not None)
            if todo.curve_steps:
                learners, mismatch = await self._run(CURVE, learners_along, self.database_url, todo.session_id,
                                                     todo.curve_steps)
                shares = [await self._run(CURVE, probe_share, agent, todo.behavior, p.probe_episodes, p.probe_seed)
                          for agent in learners]
                await asyncio.to_thread(self._read, service.store_curve, participant_id=participant_id,
                                        steps=todo.curve_steps[:len(shares)], shares=shares, dt=DT, error=mismatch)
        except asyncio.CancelledError:
            raise
        except Exception:
            log.exception("robot study: the job of participant %s failed", participant_id)

