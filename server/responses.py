"""Serving a participant's current trial and recording answers, exactly once each."""

from __future__ import annotations

from sqlalchemy import or_, select, update
from sqlalchemy.orm import Session

from server.db import utcnow
from server.errors import NOT_CURRENT, OTHER_VALUE, STUDY_DONE, Conflict
from server.models import Participant, Response
from server.schemas import Answer
from study.protocol import Trial


def current_trial(*, participant: Participant, trials: list[Trial]) -> tuple[int, Trial] | None:
    """The trial to answer next, or None when all are answered (reads only: see `mark_shown`)."""
    index = participant.n_responses
    if index >= len(trials):
        return None
    return index, trials[index]


def mark_shown(*, session: Session, participant_id: str, index: int) -> None:
    """Note when trial `index` was first served: only while it is still the current one and not noted yet,
    so a late or repeated call changes nothing."""
    session.execute(update(Participant).where(
        Participant.id == participant_id, Participant.n_responses == index,
        or_(Participant.shown_index.is_(None), Participant.shown_index != index),
    ).values(shown_index=index, shown_at=utcnow()))


def record_response(*, session: Session, participant: Participant, body: Answer, trials: list[Trial]) -> tuple[Response, bool]:
    """Store an answer to the current trial: (row, created). A retry of a stored answer is (row, False)."""
    stored = session.scalar(select(Response).where(
        Response.participant_id == participant.id, Response.episode == body.episode, Response.step == body.step))
    if stored is not None:
        if stored.value != body.value:
            raise Conflict(OTHER_VALUE)
        return stored, False
    index = participant.n_responses
    if index >= len(trials):
        raise Conflict(STUDY_DONE)
    trial = trials[index]
    if (trial.episode, trial.step) != (body.episode, body.step):
        raise Conflict(NOT_CURRENT)
    now = utcnow()
    response = Response(
        participant_id=participant.id, trial_index=index, condition=participant.condition, phase=trial.phase,
        episode=trial.episode, step=trial.step, state=list(trial.state), action=trial.action,
        next_state=list(trial.next_state), value=body.value, touched=body.touched,
        shown_at=participant.shown_at if participant.shown_index == index else None,
        answered_at=now, client_ms=body.client_ms,
    )
    session.add(response)
    participant.n_responses = index + 1
    if participant.n_responses == len(trials):
        participant.status = "completed"
        participant.completed_at = now
    session.flush()
    return response, True
