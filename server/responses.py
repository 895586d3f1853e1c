"""Serving a participant's current trial and recording answers, exactly once each."""

from __future__ import annotations

from dataclasses import replace
from datetime import datetime
from typing import NamedTuple

from sqlalchemy import bindparam, insert, or_, select, update
from sqlalchemy.orm import Session

from server.db import utcnow
from server.errors import NOT_CURRENT, OTHER_VALUE, STUDY_DONE, Conflict
from server.models import Response
from server.participants import P, Seat, authorise
from server.schemas import Answer
from study.protocol import Trial

R = Response.__table__
INSERT = insert(R)
STORED = select(R.c.value, R.c.answered_at).where(
    R.c.participant_id == bindparam("pid"), R.c.episode == bindparam("episode"), R.c.step == bindparam("step"))
SHOW = update(P).where(P.c.id == bindparam("pid"), P.c.n_responses == bindparam("index"),
                       or_(P.c.shown_index.is_(None), P.c.shown_index != bindparam("index")))
ADVANCE = update(P).where(P.c.id == bindparam("pid"))


class Stored(NamedTuple):
    value: float
    answered_at: datetime


def current_trial(*, participant: Seat, trials: list[Trial]) -> tuple[int, Trial] | None:
    """The trial to answer next, or None when all are answered."""
    index = participant.n_responses
    return (index, trials[index]) if index < len(trials) else None


def mark_shown(*, session: Session, participant_id: str, index: int) -> None:
    """Note that trial `index` was served, unless an earlier reply already did or it was answered.

    One conditional UPDATE: reading the trial takes no lock, and a race with an answer or
    another tab cannot move `shown_at` of a trial already shown."""
    session.connection().execute(SHOW, {"pid": participant_id, "index": index, "shown_index": index, "shown_at": utcnow()})


def answer(*, session: Session, participant_id: str, token: str | None, body: Answer,
           trials: dict[str, list[Trial]]) -> tuple[Seat, Stored, bool]:
    """Store the answer to the current trial, in one transaction: (participant after it, the
    stored answer, created). A retry of a stored answer is (.., False); a different value 409.

    The participant's row is locked first, so one participant's answers are decided in turn;
    the next trial is marked shown, since the reply carries it."""
    seat = authorise(session=session, participant_id=participant_id, token=token, lock=True)
    conn = session.connection()
    mine = trials[seat.condition]
    index = seat.n_responses
    trial = mine[index] if index < len(mine) else None
    if trial is None or (trial.episode, trial.step) != (body.episode, body.step):
        stored = conn.execute(STORED, {"pid": seat.id, "episode": body.episode, "step": body.step}).first()
        if stored is None:
            raise Conflict(STUDY_DONE if trial is None else NOT_CURRENT)
        if stored.value != body.value:
            raise Conflict(OTHER_VALUE)
        return seat, Stored(*stored), False
    now = utcnow()
    conn.execute(INSERT, {
        "participant_id": seat.id, "trial_index": index, "condition": seat.condition, "phase": trial.phase,
        "episode": trial.episode, "step": trial.step, "state": list(trial.state), "action": trial.action,
        "next_state": list(trial.next_state), "value": body.value, "touched": body.touched,
        "shown_at": seat.shown_at if seat.shown_index == index else None, "answered_at": now,
        "client_ms": body.client_ms})
    after = replace(seat, n_responses=index + 1, shown_index=index + 1, shown_at=now)
    done = after.n_responses == len(mine)
    conn.execute(ADVANCE, {"pid": seat.id, "n_responses": after.n_responses, "shown_index": after.shown_index,
                           "shown_at": now, "status": "completed" if done else "active", "completed_at": now if done else None})
    return after, Stored(body.value, now), True
