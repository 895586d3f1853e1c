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

A session's timeline changes only with its stored step and events, so the app keeps the last
few (`Timelines`); a finished session's is computed once, in a process of the app's own (the
replay never runs in the interpreter that ticks live sessions).
"""

from __future__ import annotations

import asyncio
import math
import multiprocessing
from collections import OrderedDict
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import orjson
from sqlalchemy import or_, select
from sqlalchemy.orm import Session

from server.core.errors import Conflict, NotFound
from server.live import store
from server.live.schemas import UNKNOWN_LIVE
from server.participants.tables import Participant
from server.robot_study.tables import RobotRun
from study.live import LiveSession, replay
from study.live.replay import LoggedEvent
from study.robot.turtlebot import ACTIONS

REPLAY_DIFFERS = "the session's stored log does not replay exactly (coachlab replay says where)"
REACH_WEIGHT = 0.01
DIGITS = 6
"""Probabilities are rounded as the stored events' are (server.live.store)."""
KEPT = 8
"""Timelines an app keeps."""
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

    mismatch = replay(live, stored.events, stored.actions, stored.upto, on_decision=on_decision, on_applied=on_applied)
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


_engines: dict = {}


def encoded_from(database_url: str, session_id: str) -> tuple[tuple | None, bytes | None]:
    """In the pool's process: (key, encoded timeline) of the stored session; (key, None) when it does not
    replay exactly, (None, None) when it is gone (no exceptions across the process boundary)."""
    if database_url not in _engines:
        from server.core.db import make_engine, make_session_factory, read_only

        _engines[database_url] = make_session_factory(read_only(make_engine(database_url)))
    with _engines[database_url]() as session, session.begin():
        try:
            stored = read(session=session, session_id=session_id)
        except NotFound:
            return None, None
    try:
        return stored.key, encoded(stored)
    except Conflict:
        return stored.key, None


def ready() -> bool:
    """Nothing: the pool's process has imported this module (and the replay's) once it answers."""
    return True


class Timelines:
    """The last KEPT timelines computed (as encoded JSON), by (session, stored step, stored events), and the
    process that computes them: one per app.

    A replay is a second and more of pure computation (a 3-minute session's 5,400 decisions through the
    robot's physics, camera and learner): it runs in a process of its own, as the robot study's jobs do,
    never in a thread of the interpreter that ticks live sessions at 30 Hz (it would hold their lock for
    the whole replay). The process starts when a researcher signs in (`warm`: GET /api/admin/whoami,
    the console's first call), so the import is done before the first replay is asked for."""

    def __init__(self, database_url: str | None = None) -> None:
        self.database_url = database_url
        self._kept: OrderedDict[tuple, bytes] = OrderedDict()
        self._pool = None

    def pool(self):
        if self._pool is None:
            context = multiprocessing.get_context("forkserver" if "forkserver" in multiprocessing.get_all_start_methods()
                                                  else "spawn")
            self._pool = ProcessPoolExecutor(1, mp_context=context)
        return self._pool

    def warm(self) -> None:
        """Start the process now (its imports take a second or two), if it is not running."""
        if self._pool is None:
            self.pool().submit(ready)

    async def compute(self, session_id: str) -> bytes:
        """The session's encoded timeline, computed in the pool and kept; NotFound or Conflict as `compute`."""
        key, body = await asyncio.get_running_loop().run_in_executor(self.pool(), encoded_from, self.database_url,
                                                                     session_id)
        if key is None:
            raise NotFound(UNKNOWN_LIVE)
        if body is None:
            raise Conflict(REPLAY_DIFFERS)
        self.keep(key, body)
        return body

    def stop(self) -> None:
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
