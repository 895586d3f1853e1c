"""The comprehension check and the questionnaire: checking and storing a participant's answers, once each."""

from __future__ import annotations

import functools
import sys

from sqlalchemy import bindparam, func, insert, select
from sqlalchemy.orm import Session

from server.core.db import utcnow
from server.core.errors import (
    NO_CHECK,
    NO_QUESTIONNAIRE,
    NOT_CURRENT_ATTEMPT,
    OTHER_ANSWERS,
    Conflict,
    Invalid,
    NotFound,
)
from server.participants.schemas import CheckAttempt, QuestionnaireAnswers
from server.participants.service import ParticipantRecord
from server.participants.tables import FormAnswer, Participant
from study.texts import Comprehension, Questionnaire, QuestionnaireItem

CHECK, QUESTIONNAIRE = "comprehension", "questionnaire"
CHECK_INCOMPLETE = "answer every question of the check: {questions}"
NOT_A_CHOICE = "{choice} is not a choice of question {question}"
NOT_ON_SCALE = "item {item}: a whole number from {low} to {high}"
NOT_WORDS = "item {item}: an answer in words"
NOT_ITS_CHOICE = "item {item}: {value} is not one of its choices"
UNKNOWN_ITEM = "no questionnaire item {item}"
NEEDS_ANSWER = "item {item} needs an answer"
CHECK_REFUSALS = (CHECK_INCOMPLETE, NOT_A_CHOICE)
QUESTIONNAIRE_REFUSALS = (UNKNOWN_ITEM, NOT_ON_SCALE, NOT_WORDS, NOT_ITS_CHOICE, NEEDS_ANSWER)
"""The details of a well-formed body's answers refused (422), the fields in braces (quoted ids and values)."""


FORM_ANSWERS = FormAnswer.__table__
_STORED = select(FORM_ANSWERS.c.item, FORM_ANSWERS.c.answer, FORM_ANSWERS.c.correct).where(
    FORM_ANSWERS.c.participant_id == bindparam("pid"), FORM_ANSWERS.c.form == bindparam("form_"),
    FORM_ANSWERS.c.attempt == bindparam("attempt_"))
_LAST_ATTEMPT = select(func.max(FORM_ANSWERS.c.attempt)).where(
    FORM_ANSWERS.c.participant_id == bindparam("pid"), FORM_ANSWERS.c.form == bindparam("form_"))
_INSERT = insert(FORM_ANSWERS)
"""Built once, run with parameters, on the transaction's connection (Core, as the answers are): a
participant's check and questionnaire run in the same batched transactions as the crowd's answers."""


def _stored(session: Session, participant: ParticipantRecord, form: str, attempt: int) -> dict:
    """item -> its stored row (answer, correct) of this attempt at the form."""
    rows = session.connection().execute(_STORED, {"pid": participant.id, "form_": form, "attempt_": attempt})
    return {r.item: r for r in rows}


def _store(session: Session, participant: ParticipantRecord, form: str, attempt: int, answers: dict[str, tuple[str, bool | None]]) -> None:
    now = utcnow()
    session.connection().execute(_INSERT, [
        {"participant_id": participant.id, "form": form, "attempt": attempt, "item": item, "answer": answer,
         "correct": correct, "answered_at": now} for item, (answer, correct) in answers.items()])


def record_check(*, session: Session, participant: ParticipantRecord, body: CheckAttempt,
                 check: Comprehension | None) -> tuple[bool, bool]:
    """Mark and store one attempt at the check: (passed, created). The same attempt again is a retry."""
    if check is None:
        raise NotFound(NO_CHECK)
    questions = {q.id: q for q in check.questions}
    if set(body.answers) != set(questions):
        raise Invalid(CHECK_INCOMPLETE.format(questions=", ".join(questions)))
    for qid, choice in body.answers.items():
        if choice not in questions[qid].choices:
            raise Invalid(NOT_A_CHOICE.format(choice=repr(choice), question=repr(qid)))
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
            raise Invalid(NOT_ON_SCALE.format(item=repr(item.id), low=item.scale_min, high=item.scale_max))
        return str(value)
    if not isinstance(value, str):
        raise Invalid(NOT_WORDS.format(item=repr(item.id)))
    if item.kind == "choice" and value not in item.choices:
        raise Invalid(NOT_ITS_CHOICE.format(item=repr(item.id), value=repr(value)))
    return value.strip()


def record_questionnaire(*, session: Session, participant: ParticipantRecord, body: QuestionnaireAnswers,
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
        raise Invalid(UNKNOWN_ITEM.format(item=repr(unknown[0])))
    answers = {k: _checked(items[k], v) for k, v in body.answers.items()}
    answers = {k: v for k, v in answers.items() if v != ""}
    missing = [i.id for i in questionnaire.items if i.required and i.id not in answers]
    if missing:
        raise Invalid(NEEDS_ANSWER.format(item=repr(missing[0])))
    stored = _stored(session, participant, QUESTIONNAIRE, 1)
    if stored:
        if {k: r.answer for k, r in stored.items() if k != DONE_ITEM} != answers:
            raise Conflict(OTHER_ANSWERS)
        return len(answers), False
    _store(session, participant, QUESTIONNAIRE, 1, {**{k: (v, None) for k, v in answers.items()}, DONE_ITEM: ("", None)})
    return len(answers), True


FORM_COLUMNS = ["participant_id", "cohort", "condition", "attempt", "item", "answer", "correct", "answered_at", "study"]
"""The columns of the questionnaire and comprehension exports, every study's."""

DONE_ITEM = "_submitted"
"""A row marking the questionnaire as submitted, so that one with every optional item left blank counts as done."""


def questionnaire_done(*, session: Session, participant: ParticipantRecord) -> bool:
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
             "answered_at": a.answered_at.isoformat(timespec="milliseconds"), "study": study}
            for a, cohort, condition in session.execute(query)]


@functools.cache
def not_blank() -> str:
    """A JSON Schema pattern for text that `str.strip` leaves non-empty: a character Python does not count
    as white space (JSON Schema's \\S knows other ones: U+FEFF is white space to it, U+001C not)."""
    space = (chr(c) for c in range(sys.maxunicode + 1) if chr(c).isspace())
    return "[^" + "".join(f"\\u{ord(c):04x}" for c in space) + "]"


def check_schema(check: Comprehension) -> dict:
    """The JSON Schema of a CheckAttempt's answers that `record_check` takes: one of its choices for every question."""
    return {"type": "object", "additionalProperties": False, "required": [q.id for q in check.questions],
            "properties": {q.id: {"enum": list(q.choices)} for q in check.questions}}


def questionnaire_schema(questionnaire: Questionnaire) -> dict:
    """The JSON Schema of QuestionnaireAnswers' answers that `record_questionnaire` takes: its items only, a
    whole number on a scale, one of a choice item's choices, text (not blank where the item is required)."""
    def item(i: QuestionnaireItem) -> dict:
        if i.kind == "scale":
            return {"type": "integer", "minimum": i.scale_min, "maximum": i.scale_max}
        if i.kind == "choice":
            return {"enum": list(i.choices)}
        return {"type": "string", "maxLength": 2000, **({"pattern": not_blank()} if i.required else {})}

    return {"type": "object", "additionalProperties": False, "required": [i.id for i in questionnaire.items if i.required],
            "properties": {i.id: item(i) for i in questionnaire.items}}
