"""The comprehension check and the questionnaire: checking and storing a participant's answers, once each."""

from __future__ import annotations

from sqlalchemy import bindparam, func, insert, select
from sqlalchemy.orm import Session

from server.db import utcnow
from server.errors import (NO_CHECK, NO_QUESTIONNAIRE, NOT_CURRENT_ATTEMPT, OTHER_ANSWERS, Conflict,
                           Invalid, NotFound)
from server.models import FormAnswer, Participant
from server.schemas import CheckAttempt, QuestionnaireAnswers
from study.texts import Comprehension, Questionnaire, QuestionnaireItem

CHECK, QUESTIONNAIRE = "comprehension", "questionnaire"


FORM_ANSWERS = FormAnswer.__table__
_STORED = select(FORM_ANSWERS.c.item, FORM_ANSWERS.c.answer, FORM_ANSWERS.c.correct).where(
    FORM_ANSWERS.c.participant_id == bindparam("pid"), FORM_ANSWERS.c.form == bindparam("form_"),
    FORM_ANSWERS.c.attempt == bindparam("attempt_"))
_LAST_ATTEMPT = select(func.max(FORM_ANSWERS.c.attempt)).where(
    FORM_ANSWERS.c.participant_id == bindparam("pid"), FORM_ANSWERS.c.form == bindparam("form_"))
_INSERT = insert(FORM_ANSWERS)
"""Built once, run with parameters, on the transaction's connection (Core, as the answers are): a
participant's check and questionnaire run in the same batched transactions as the crowd's answers."""


def _stored(session: Session, participant, form: str, attempt: int) -> dict:
    """item -> its stored row (answer, correct) of this attempt at the form."""
    rows = session.connection().execute(_STORED, {"pid": participant.id, "form_": form, "attempt_": attempt})
    return {r.item: r for r in rows}


def _store(session: Session, participant, form: str, attempt: int, answers: dict[str, tuple[str, bool | None]]) -> None:
    now = utcnow()
    session.connection().execute(_INSERT, [
        {"participant_id": participant.id, "form": form, "attempt": attempt, "item": item, "answer": answer,
         "correct": correct, "answered_at": now} for item, (answer, correct) in answers.items()])


def record_check(*, session: Session, participant: Participant, body: CheckAttempt,
                 check: Comprehension | None) -> tuple[bool, bool]:
    """Mark and store one attempt at the check: (passed, created). The same attempt again is a retry."""
    if check is None:
        raise NotFound(NO_CHECK)
    questions = {q.id: q for q in check.questions}
    if set(body.answers) != set(questions):
        raise Invalid(f"answer every question of the check: {', '.join(questions)}")
    for qid, choice in body.answers.items():
        if choice not in questions[qid].choices:
            raise Invalid(f"{choice!r} is not a choice of question {qid!r}")
    stored = _stored(session, participant, CHECK, body.attempt)
    if stored:
        if {k: r.answer for k, r in stored.items()} != body.answers:
            raise Conflict(OTHER_ANSWERS)
        return all(r.correct for r in stored.values()), False
    last = session.connection().execute(_LAST_ATTEMPT, {"pid": participant.id, "form_": CHECK}).scalar() or 0
    if body.attempt != last + 1:
        raise Conflict(NOT_CURRENT_ATTEMPT)
    marked = {qid: (choice, choice == questions[qid].correct) for qid, choice in body.answers.items()}
    _store(session, participant, CHECK, body.attempt, marked)
    return all(ok for _, ok in marked.values()), True


def _checked(item: QuestionnaireItem, value: str | int) -> str:
    """One answer as stored text; a bad one is Invalid with the item named."""
    if item.kind == "scale":
        if isinstance(value, str) or not item.scale_min <= value <= item.scale_max:
            raise Invalid(f"item {item.id!r}: a whole number from {item.scale_min} to {item.scale_max}")
        return str(value)
    if not isinstance(value, str):
        raise Invalid(f"item {item.id!r}: an answer in words")
    if item.kind == "choice" and value not in item.choices:
        raise Invalid(f"item {item.id!r}: {value!r} is not one of its choices")
    return value.strip()


def record_questionnaire(*, session: Session, participant: Participant, body: QuestionnaireAnswers,
                         questionnaire: Questionnaire | None, not_yet: str | None = None) -> tuple[int, bool]:
    """Store the questionnaire once its time has come: (items stored, created). The same answers again are a retry.

    `not_yet`: why it is too early (the Conflict's detail, e.g. trials still to answer); None when it is time."""
    if questionnaire is None:
        raise NotFound(NO_QUESTIONNAIRE)
    if not_yet is not None:
        raise Conflict(not_yet)
    items = {i.id: i for i in questionnaire.items}
    unknown = sorted(set(body.answers) - set(items))
    if unknown:
        raise Invalid(f"no questionnaire item {unknown[0]!r}")
    answers = {k: _checked(items[k], v) for k, v in body.answers.items()}
    answers = {k: v for k, v in answers.items() if v != ""}
    missing = [i.id for i in questionnaire.items if i.required and i.id not in answers]
    if missing:
        raise Invalid(f"item {missing[0]!r} needs an answer")
    stored = _stored(session, participant, QUESTIONNAIRE, 1)
    if stored:
        if {k: r.answer for k, r in stored.items() if k != DONE_ITEM} != answers:
            raise Conflict(OTHER_ANSWERS)
        return len(answers), False
    _store(session, participant, QUESTIONNAIRE, 1, {**{k: (v, None) for k, v in answers.items()}, DONE_ITEM: ("", None)})
    return len(answers), True


DONE_ITEM = "_submitted"
"""A row marking the questionnaire as submitted, so that one with every optional item left blank counts as done."""


def questionnaire_done(*, session: Session, participant: Participant) -> bool:
    return session.scalar(select(FormAnswer.id).where(
        FormAnswer.participant_id == participant.id, FormAnswer.form == QUESTIONNAIRE,
        FormAnswer.item == DONE_ITEM)) is not None


def check_attempts(session: Session) -> dict[str, int]:
    """participant_id -> attempts at the comprehension check."""
    return dict(session.execute(select(FormAnswer.participant_id, func.count(func.distinct(FormAnswer.attempt)))
                                .where(FormAnswer.form == CHECK).group_by(FormAnswer.participant_id)).all())


def answer_rows_from(session: Session, form: str, study: str = "dog") -> list[dict]:
    """One row per stored answer of `form` by the study's participants, in the order given."""
    query = (select(FormAnswer, Participant.cohort, Participant.condition).join(Participant)
             .where(FormAnswer.form == form, FormAnswer.item != DONE_ITEM, Participant.study == study)
             .order_by(FormAnswer.participant_id, FormAnswer.attempt, FormAnswer.id))
    return [{"participant_id": a.participant_id, "cohort": cohort, "condition": condition, "attempt": a.attempt,
             "item": a.item, "answer": a.answer, "correct": "" if a.correct is None else int(a.correct),
             "answered_at": a.answered_at.isoformat(timespec="milliseconds")}
            for a, cohort, condition in session.execute(query)]
