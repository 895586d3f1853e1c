"""The comprehension check and the questionnaire: the participant's answers besides the trials.

Both are batched (`Database.run(batch=True)`): their work refuses a request only before it writes, so
under a crowd they share transactions, and a commit, with the answers."""

from fastapi import APIRouter, Response, status
from sqlalchemy.orm import Session

from server.core.deps import (
    PARTICIPANT_AUTH,
    DatabaseDep,
    StudiesDep,
    TokenDep,
    participant_of,
    served_of,
)
from server.core.errors import (
    NO_CHECK,
    NO_QUESTIONNAIRE,
    NOT_CURRENT_ATTEMPT,
    OTHER_ANSWERS,
    TRIALS_FIRST,
    documented,
)
from server.participants import forms
from server.participants.schemas import (
    CheckAttempt,
    CheckResult,
    QuestionnaireAnswers,
    QuestionnaireStored,
)
from server.studies.service import StudyProtocols
from study.dog.protocol import Protocol

router = APIRouter(prefix="/api/participants", tags=["participants"])


def narrow_answers(spec: dict, path: str, answers: dict) -> None:
    """The OpenAPI document's body of POST `path` with its `answers` as `answers` says (the protocol's form)."""
    media = spec["paths"][path]["post"]["requestBody"]["content"]["application/json"]
    model = media["schema"]["allOf"][0] if "allOf" in media["schema"] else media["schema"]  # idempotent
    media["schema"] = {"allOf": [model, {"properties": {"answers": answers}}]}


def document_forms(spec: dict, protocol: Protocol) -> dict:
    """The OpenAPI document with the check's and the questionnaire's answers as this protocol's forms take them."""
    if protocol.texts.comprehension is not None:
        narrow_answers(spec, f"{router.prefix}/{{participant_id}}/comprehension",
                       forms.check_schema(protocol.texts.comprehension))
    if protocol.texts.questionnaire is not None:
        narrow_answers(spec, f"{router.prefix}/{{participant_id}}/questionnaire",
                       forms.questionnaire_schema(protocol.texts.questionnaire))
    return spec


def _check(*, session: Session, participant_id: str, token: str | None, body: CheckAttempt, studies: StudyProtocols):
    participant = participant_of(session, participant_id, token)
    protocol = served_of(session, studies, participant).protocol
    return forms.record_check(session=session, participant=participant, body=body, check=protocol.texts.comprehension)


@router.post("/{participant_id}/comprehension", response_model=CheckResult, status_code=status.HTTP_201_CREATED,
             responses={200: {"description": "The same attempt again: stored once"},
                        **documented(*PARTICIPANT_AUTH, (404, NO_CHECK), (409, NOT_CURRENT_ATTEMPT), (409, OTHER_ANSWERS),
                                    *((422, d) for d in forms.CHECK_REFUSALS))})
async def post_check(participant_id: str, body: CheckAttempt, token: TokenDep, db: DatabaseDep, studies: StudiesDep,
                     response: Response) -> CheckResult:
    """Mark and store one attempt at the comprehension check."""
    passed, created = await db.run(_check, batch=True, participant_id=participant_id, token=token, body=body,
                                   studies=studies)
    if not created:
        response.status_code = status.HTTP_200_OK
    return CheckResult(attempt=body.attempt, passed=passed)


def _questionnaire(*, session: Session, participant_id: str, token: str | None, body: QuestionnaireAnswers,
                   studies: StudyProtocols):
    participant = participant_of(session, participant_id, token)
    served = served_of(session, studies, participant)
    protocol, trials = served.protocol, served.trials
    not_yet = TRIALS_FIRST if participant.n_responses < len(trials[participant.condition]) else None
    return forms.record_questionnaire(session=session, participant=participant, body=body,
                                      questionnaire=protocol.texts.questionnaire, not_yet=not_yet)


@router.post("/{participant_id}/questionnaire", response_model=QuestionnaireStored,
             status_code=status.HTTP_201_CREATED,
             responses={200: {"description": "The same answers again: stored once"},
                        **documented(*PARTICIPANT_AUTH, (404, NO_QUESTIONNAIRE), (409, TRIALS_FIRST), (409, OTHER_ANSWERS),
                                    *((422, d) for d in forms.QUESTIONNAIRE_REFUSALS))})
async def post_questionnaire(participant_id: str, body: QuestionnaireAnswers, token: TokenDep, db: DatabaseDep,
                             studies: StudiesDep, response: Response) -> QuestionnaireStored:
    """Store the questionnaire's answers (after the last trial); then the trial call gives the completion code."""
    items, created = await db.run(_questionnaire, batch=True, participant_id=participant_id, token=token, body=body,
                                  studies=studies)
    if not created:
        response.status_code = status.HTTP_200_OK
    return QuestionnaireStored(items=items)
