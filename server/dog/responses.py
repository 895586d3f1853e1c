"""Serving a participant's current trial and recording answers, exactly once each."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

from sqlalchemy import bindparam, insert, or_, select, update
from sqlalchemy.orm import Session

from server.core.db import utcnow
from server.core.errors import NOT_CURRENT, OTHER_VALUE, STUDY_DONE, Conflict
from server.dog.schemas import Answer
from server.participants.service import PARTICIPANTS, ParticipantRecord
from server.participants.tables import Response
from study.dog.protocol import Trial

RESPONSES = Response.__table__
_INSERT = insert(RESPONSES)
_STORED = select(RESPONSES.c.episode, RESPONSES.c.step, RESPONSES.c.value, RESPONSES.c.answered_at).where(
    RESPONSES.c.participant_id == bindparam("pid"), RESPONSES.c.episode == bindparam("ep"),
    RESPONSES.c.step == bindparam("st"))
_ANSWERED = update(PARTICIPANTS).where(PARTICIPANTS.c.id == bindparam("pid"))
"""The answer path's statements, built once and run with parameters (the SET clause from the
parameters' names): building a statement and its cache key per answer cost more than running it."""
_ANSWERED_AND_INSERT: dict[tuple[str, ...], object] = {}
"""PostgreSQL: the UPDATE as a data-modifying CTE of the INSERT, one statement (one round trip, which a
batch of answers waits for in turn) instead of two; by the participant's columns the answer changes.
Every parameter is prefixed: a parameter named as a column would join the UPDATE's SET clause."""


def _answered_and_insert(changed: tuple[str, ...]):
    if changed not in _ANSWERED_AND_INSERT:
        answered = (update(PARTICIPANTS).where(PARTICIPANTS.c.id == bindparam("pid"))
                    .values({k: bindparam(f"p_{k}") for k in changed}).cte("answered"))
        _ANSWERED_AND_INSERT[changed] = insert(RESPONSES).values(
            {c.name: bindparam(f"r_{c.name}") for c in RESPONSES.c if c.name != "id"}).add_cte(answered)
    return _ANSWERED_AND_INSERT[changed]


def current_trial(*, participant: ParticipantRecord, trials: list[Trial]) -> tuple[int, Trial] | None:
    """The trial to answer next, or None when all are answered (reads only: see `mark_shown`)."""
    index = participant.n_responses
    if index >= len(trials):
        return None
    return index, trials[index]


def mark_shown(*, session: Session, participant_id: str, index: int) -> None:
    """Note when trial `index` was first served: only while it is still the current one and not noted yet,
    so a late or repeated call changes nothing."""
    p = PARTICIPANTS.c
    session.execute(update(PARTICIPANTS).where(
        p.id == participant_id, p.n_responses == index, or_(p.shown_index.is_(None), p.shown_index != index),
    ).values(shown_index=index, shown_at=utcnow()))


def record_response(*, session: Session, participant: ParticipantRecord, body: Answer, trials: list[Trial],
                    next_shown: bool = False) -> tuple[SimpleNamespace, bool, ParticipantRecord]:
    """Store an answer to the current trial: (row, created, the participant as it now stands). A retry of a
    stored answer is (row, False, participant).

    `participant` is the locked row (participant_of). `next_shown`: the reply serves the next trial, so
    note it as shown now.
    Core statements, as few as the rules allow: this runs once per answer, and the ORM's unit of
    work cost more than the statements. An answer to the current trial cannot be stored already
    ((episode, step) is unique within a sequence, study.dog.protocol), so only an answer to another
    trial, a retry or a mistake, needs the lookup."""
    index, trial = current_trial(participant=participant, trials=trials) or (None, None)
    conn = session.connection()
    if trial is None or (trial.episode, trial.step) != (body.episode, body.step):
        stored = conn.execute(_STORED, {"pid": participant.id, "ep": body.episode, "st": body.step}).first()
        if stored is None:
            raise Conflict(STUDY_DONE if trial is None else NOT_CURRENT)
        if stored.value != body.value:
            raise Conflict(OTHER_VALUE)
        return SimpleNamespace(**stored._asdict()), False, participant
    now = utcnow()
    answer = dict(
        participant_id=participant.id, trial_index=index, condition=participant.condition, phase=trial.phase,
        episode=trial.episode, step=trial.step, state=list(trial.state), action=trial.action,
        next_state=list(trial.next_state), value=body.value, touched=body.touched,
        shown_at=participant.shown_at if participant.shown_index == index else None,
        answered_at=now, client_ms=body.client_ms,
    )
    changed = {"n_responses": index + 1}
    if index + 1 == len(trials):
        changed |= {"status": "completed", "completed_at": now}
    elif next_shown:
        changed |= {"shown_index": index + 1, "shown_at": now}
    if conn.dialect.name == "postgresql":
        conn.execute(_answered_and_insert(tuple(changed)), {"pid": participant.id, **{f"r_{k}": v for k, v in answer.items()},
                                                             **{f"p_{k}": v for k, v in changed.items()}})
    else:  # SQLite has no data-modifying CTE; its statements are calls in this process, not round trips
        conn.execute(_INSERT, answer)
        conn.execute(_ANSWERED, {"pid": participant.id, **changed})
    return (SimpleNamespace(episode=trial.episode, step=trial.step, value=body.value, answered_at=now), True,
            dataclasses.replace(participant, **changed))
