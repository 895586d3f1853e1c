"""A live session's timeline for the console's replay: every decision and every press, as `coachlab replay` finds them.

`coachlab replay` re-runs a stored session from its seed through its stored events
(server.live.store.stored_log, store.build, study.live.replay) and checks every decision. The
timeline is that same replay, listened to: each decision's step, clock, action and the
policy's probabilities (the frame the replay makes), the robot's pose and the objects, and
each press with the decision it was credited to, the policy's probabilities at that decision
just before the learning step that took the press (the learner's own report, `Credit.probs`,
as the live session stored it) and just after it (the same decision's camera features under
the updated learner). COACH's learning step is the one that closes the press's
decision; TAMER fits a step only once its credit window has passed, so its "after" is most
often its "before".

`reach` is how far back the press's credit went: TAMER's credited decisions (the stored shares);
for COACH the decisions whose eligibility-trace weight is still at least REACH_WEIGHT of the
credited one's (lambda^k >= REACH_WEIGHT, within the bout: a pause or a change of mode clears
the traces). COACH's long trace is a replacing one (docs/robot.md), so for a +4 this is the
reach of its decay, not of every feature.

A session's timeline changes only with its stored step and events. So it is made once, when the
session is released (its page went, its time ran out, the worker stopped) or found released with no
timeline of its step (`Timelines`' sweep: a crashed worker's sessions, databases older than the table),
and stored (console.tables.StoredTimeline): a replay then opens with a read, on any worker. A session
still driven (paused, say) is replayed when asked for. The re-runs happen in a process of the app's
own, at a lower priority (the replay never runs in, nor takes a core from, the interpreter that ticks
live sessions); the app also keeps the last few timelines it sent.
"""

from __future__ import annotations

import asyncio
import logging
import math
import zlib
from collections import OrderedDict
from dataclasses import dataclass
from datetime import datetime, timedelta

import orjson
from sqlalchemy import or_, select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from server.console.tables import StoredTimeline
from server.core.db import sqlite_path, utcnow
from server.core.errors import Conflict, NotFound
from server.core.processes import worker_pool
from server.live import store
from server.live.tables import LiveSessionRow
from server.live.schemas import UNKNOWN_LIVE
from server.participants.tables import Participant
from server.robot_study.tables import RobotRun
from study.live import LiveSession, replay
from study.live.replay import LoggedEvent
from study.robot.turtlebot import ACTIONS

log = logging.getLogger("coachlab.console")

REPLAY_DIFFERS = "the session's stored log does not replay exactly (coachlab replay says where)"
REACH_WEIGHT = 0.01
DIGITS = 6
"""Probabilities are rounded as the stored events' are (server.live.store)."""
KEPT = 8
"""Timelines an app keeps."""
SWEEP_S = 5.0
"""How often an idle app looks for released sessions without a timeline."""
NICE = 5
"""The replays' process yields the cores to the app's own (live sessions tick at 30 Hz)."""
LOOKBACK = 1000
"""Decisions whose features are kept for the presses to come: more than COACH's largest delay (300) and
TAMER's credit window (0.8 s: 24 decisions) reach back."""


def study_of_session(*, session: Session, session_id: str) -> tuple[bool, str | None]:
    """(whether the live session exists, the study of the participant whose practice or training it is, or None)."""
    row = store.find(session=session, session_id=session_id)
    if row is None:
        return False, None
    slug = session.scalar(select(Participant.study).join(RobotRun, RobotRun.participant_id == Participant.id)
                          .where(or_(RobotRun.practice_session_id == session_id,
                                     RobotRun.training_session_id == session_id)).limit(1))
    return True, slug


@dataclass
class Stored:
    """What a timeline is computed from, read in one transaction: the session as created and its log."""

    key: tuple
    study: str | None
    live: LiveSession
    events: list[LoggedEvent]
    actions: list[int]
    upto: int


def read(*, session: Session, session_id: str) -> Stored:
    """The stored session's log (NotFound for an unknown id)."""
    row = store.find(session=session, session_id=session_id)
    if row is None:
        raise NotFound(UNKNOWN_LIVE)
    _, study = study_of_session(session=session, session_id=session_id)
    events, actions = store.stored_log(session=session, row=row)
    return Stored((row.id, row.step, row.n_events), study, store.build(row), events, actions, row.step)


def _round(probs) -> list[float] | None:
    return None if probs is None else [round(float(p), DIGITS) for p in probs]


def _xy(p) -> dict | None:
    return None if p is None else {"x": round(float(p[0]), 4), "y": round(float(p[1]), 4)}


def _coach_reach(trace: float | None, credited: int, bout_start: int) -> list[int]:
    if trace is None or trace <= 0.0 or trace >= 1.0:
        return [bout_start, credited]
    back = int(math.floor(math.log(REACH_WEIGHT) / math.log(trace) + 1e-9))
    return [max(bout_start, credited - back), credited]


def compute(stored: Stored) -> dict:
    """The timeline (schemas.Timeline) of the stored session, by study.live.replay; Conflict when the replay
    disagrees with the log (the session cannot be replayed exactly)."""
    live = stored.live
    decisions: list[dict] = []
    presses: list[dict] = []
    features: dict[int, object] = {}   # decision -> the camera features it decided on
    waiting: list = []                 # (press outcome, bout start) applied, not yet listed
    bout = {"start": 1}

    def listed() -> None:  # the learning step that took the waiting presses has run: the agent is as it left it
        for outcome, start in waiting:
            credit, credited = outcome.credit, outcome.credited_step
            press = {"step": outcome.step, "value": int(outcome.event.value), "credited_step": credited,
                     "probs_before": None, "probs_after": None, "reach": None}
            if credited is not None:
                press["probs_before"] = _round(credit.probs)
                press["probs_after"] = _round(live.agent.probs(features[credited]))
                if credit.shares:
                    steps = [outcome.step - back for back, _ in credit.shares]
                    press["reach"] = [min(steps), max(steps)]
                else:
                    press["reach"] = _coach_reach(credit.trace, credited, start)
            presses.append(press)
        waiting.clear()

    def on_applied(session: LiveSession, outcomes) -> None:
        features[session.step + 1] = session.env.features()
        for outcome in outcomes:
            if outcome.status != "applied":
                continue
            if outcome.event.kind == "feedback":
                waiting.append((outcome, bout["start"]))
            elif outcome.event.kind in ("pause", "mode"):  # a new bout: the traces are cleared
                bout["start"] = session.step + 1

    def on_decision(frame, scene) -> None:
        x, y, heading = frame.robot
        decisions.append({"step": frame.step, "t": round(float(frame.t), 3), "action": ACTIONS[frame.action],
                          "probs": _round(frame.probs),
                          "robot": {"x": round(float(x), 4), "y": round(float(y), 4), "heading": round(float(heading), 4)},
                          "ball": _xy(frame.ball), "cylinder": _xy(frame.cylinder)})
        listed()
        features.pop(frame.step - LOOKBACK, None)

    mismatch = replay(live, stored.events, stored.actions, stored.upto, on_decision=on_decision, on_applied=on_applied,
                      scene=False)
    if mismatch is not None:
        raise Conflict(REPLAY_DIFFERS)
    listed()
    return {"decisions": decisions, "presses": presses}


def encoded(stored: Stored) -> bytes:
    """The timeline as the route sends it: compute's JSON, encoded once (orjson), not validated into
    schemas.Timeline and dumped again (a 5,400-decision session's million bytes took a fifth of a second
    to validate, each time the route answered; tests/server/console/test_timeline.py checks the schema)."""
    return orjson.dumps(compute(stored))


def key_of(*, session: Session, session_id: str) -> tuple[tuple, str | None]:
    """(the key a timeline is kept by, the session's study) without building the session (NotFound: no such
    session): what the route reads before it decides whether to compute."""
    row = store.find(session=session, session_id=session_id)
    if row is None:
        raise NotFound(UNKNOWN_LIVE)
    return (row.id, row.step, row.n_events), study_of_session(session=session, session_id=session_id)[1]


def stored_body(*, session: Session, key: tuple) -> bytes | None:
    """The stored timeline of the session as of `key` (its JSON), None when none is stored for that step;
    Conflict when the stored log was found not to replay exactly."""
    row = session.get(StoredTimeline, key[0])
    if row is None or (row.step, row.n_events) != key[1:]:
        return None
    if row.body is None:
        raise Conflict(REPLAY_DIFFERS)
    return zlib.decompress(row.body)


def _in_transaction(session_factory, fn, **kw):
    with session_factory() as session, session.begin():
        return fn(session=session, **kw)


def released_without_timeline(*, session: Session, skip: set[tuple], before: datetime) -> tuple | None:
    """A session no worker drives (released, or its holder's lease ran out), last written before `before`,
    whose stored timeline is missing or older than its log, newest first; none of `skip`'s keys (their making
    failed here)."""
    s, t = LiveSessionRow, StoredTimeline
    rows = session.execute(
        select(s.id, s.step, s.n_events).outerjoin(t, t.session_id == s.id)
        .where(s.step > 0, s.updated_at < before, or_(s.lease_owner.is_(None), s.lease_until < utcnow()),
               or_(t.session_id.is_(None), t.step != s.step, t.n_events != s.n_events))
        .order_by(s.updated_at.desc()).limit(len(skip) + 1)).all()
    return next((tuple(r) for r in rows if tuple(r) not in skip), None)


def _store(*, session: Session, key: tuple, body: bytes | None) -> None:
    row = session.get(StoredTimeline, key[0]) or StoredTimeline(session_id=key[0])
    row.step, row.n_events, row.made_at = key[1], key[2], utcnow()
    row.body = None if body is None else zlib.compress(body, 1)
    session.add(row)


_factories: dict = {}


def prepared(database_url: str, session_id: str) -> tuple[tuple | None, bytes | None, bool]:
    """In the pool's process: (key, encoded timeline, whether it was stored) of the stored session: the timeline
    is also stored for the next replay. (key, None, _) when the session does not replay exactly (stored as
    such), (None, None, False) when it is gone. No exceptions across the process boundary but the database's
    on reading; one on storing is logged, and the timeline still given."""
    if database_url not in _factories:
        from server.core.db import make_engine, make_session_factory, read_only

        engine = make_engine(database_url, pool_size=1)
        _factories[database_url] = (make_session_factory(read_only(engine)), make_session_factory(engine))
    reader, writer = _factories[database_url]
    with reader() as session, session.begin():
        try:
            stored = read(session=session, session_id=session_id)
        except NotFound:
            return None, None, False
    try:
        body = encoded(stored)
    except Conflict:
        body = None
    try:
        with writer() as session, session.begin():
            kept = store.find(session=session, session_id=session_id) is not None
            if kept:
                _store(session=session, key=stored.key, body=body)
    except IntegrityError:  # another worker stored the same timeline first
        kept = True
    except Exception:
        log.exception("live session %s: its replay timeline could not be stored", session_id)
        kept = False
    return stored.key, body, kept


def ready() -> bool:
    """Nothing: the pool's process has imported this module (and the replay's) once it answers."""
    return True


class Timelines:
    """One app's timelines: the process that makes them, the sweep that makes each released session's
    (stored for every worker), and the last KEPT sent, by (session, stored step, stored events).

    A replay is a second and more of pure computation (a 3-minute session's 5,400 decisions through the
    robot's physics, camera and learner): it runs in a process of its own, as the robot study's jobs do,
    never in a thread of the interpreter that ticks live sessions at 30 Hz (it would hold their lock for
    the whole replay). The process starts when a researcher signs in (`warm`: GET /api/admin/whoami,
    the console's first call) or a released session needs its timeline, whichever is first.

    Several workers may make the same session's timeline at once (each sweeps): the last one stored
    wins, and they are equal."""

    def __init__(self, database_url: str | None = None, prepare: bool = True) -> None:
        self.database_url = database_url
        self.prepare = prepare and database_url is not None and (
            sqlite_path(database_url) is not None or not database_url.startswith("sqlite"))
        """Make released sessions' timelines (not for an in-memory database: the process cannot open it)."""
        self._kept: OrderedDict[tuple, bytes] = OrderedDict()
        self._pool = None
        self._running: dict[str, asyncio.Future] = {}
        self._released: set[str] = set()
        self._wake = asyncio.Event()
        self._sweeper: asyncio.Task | None = None

    def pool(self):
        if self._pool is None:
            self._pool = worker_pool(1, nice=NICE)
        return self._pool

    def warm(self) -> None:
        """Start the process now (its imports take a second or two), if it is not running."""
        if self._pool is None:
            self.pool().submit(ready)

    def start(self, session_factory) -> None:
        """Sweep for released sessions without a timeline: now, whenever one is `released`, and every SWEEP_S."""
        if self.prepare and self._sweeper is None:
            self._sweeper = asyncio.create_task(self._sweep(session_factory))

    def released(self, session_id: str) -> None:
        """A worker of this app stopped driving the session: make its timeline now."""
        self._released.add(session_id)
        self._wake.set()

    async def _sweep(self, session_factory) -> None:
        failed: set[tuple] = set()  # keys whose making raised here: not retried by this app
        quiet = False
        while True:
            while self._released:
                await self._make(self._released.pop(), failed)
            try:  # the others', written more than SWEEP_S ago: a worker makes the ones it released itself
                while (key := await asyncio.to_thread(
                        _in_transaction, session_factory, released_without_timeline, skip=set(failed),
                        before=utcnow() - timedelta(seconds=SWEEP_S))) is not None:
                    await self._make(key[0], failed, key)
                quiet = False
            except Exception as exc:  # the database is away: try again at the next sweep
                if not quiet:
                    log.warning("the replays' sweep could not read the live sessions: %s", exc)
                quiet = True
            try:
                await asyncio.wait_for(self._wake.wait(), SWEEP_S)
            except TimeoutError:
                pass
            self._wake.clear()

    async def _make(self, session_id: str, failed: set[tuple], key: tuple | None = None) -> None:
        """Make and store the session's timeline (`key`: the one the sweep found). A failure is logged and its
        key kept in `failed`, so that this app does not retry it."""
        try:
            made, _, kept = await self._prepare(session_id)
        except Exception:
            log.exception("live session %s: its replay timeline could not be made", session_id)
            made, kept = key, False
        if not kept and (made or key) is not None:
            failed.add(made or key)

    async def _prepare(self, session_id: str) -> tuple[tuple | None, bytes | None, bool]:
        """`prepared` in the pool: one re-run per session at a time (a replay asked for while the sweep makes
        the session's timeline waits for that one)."""
        running = self._running.get(session_id)
        if running is None:
            running = self._running[session_id] = asyncio.get_running_loop().run_in_executor(
                self.pool(), prepared, self.database_url, session_id)
            running.add_done_callback(lambda _: self._running.pop(session_id, None))
        return await asyncio.shield(running)

    async def compute(self, session_id: str) -> bytes:
        """The session's encoded timeline, made in the pool (and stored there) and kept; NotFound or Conflict
        as `compute`."""
        key, body, _ = await self._prepare(session_id)
        if key is None:
            raise NotFound(UNKNOWN_LIVE)
        if body is None:
            raise Conflict(REPLAY_DIFFERS)
        self.keep(key, body)
        return body

    def stop(self) -> None:
        if self._sweeper is not None:
            self._sweeper.cancel()
            self._sweeper = None
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None

    def get(self, key: tuple) -> bytes | None:
        found = self._kept.get(key)
        if found is not None:
            self._kept.move_to_end(key)
        return found

    def keep(self, key: tuple, timeline: bytes) -> None:
        self._kept[key] = timeline
        self._kept.move_to_end(key)
        while len(self._kept) > KEPT:
            self._kept.popitem(last=False)
