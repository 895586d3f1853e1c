"""The comprehension check and the questionnaire: the participant's answers besides the trials.

Both are batched (`Database.run(batch=True)`): their work refuses a request only before it writes, so
under a crowd they share transactions, and a commit, with the answers."""

from fastapi import APIRouter, Response, status
from sqlalchemy.orm import Session

from server import forms
from server.deps import DatabaseDep, ProtocolDep, TokenDep, TrialsDep, participant_of
from server.errors import (BAD_TOKEN, NO_CHECK, NO_QUESTIONNAIRE, NOT_CURRENT_ATTEMPT, OTHER_ANSWERS,
                           OTHER_PARTICIPANT, TRIALS_FIRST, documented)
from server.schemas import CheckAttempt, CheckResult, QuestionnaireAnswers, QuestionnaireStored
from study.protocol import Protocol, Trial

router = APIRouter(prefix="/api/participants", tags=["participants"])
AUTH = ((401, BAD_TOKEN), (403, OTHER_PARTICIPANT))


def _check(*, session: Session, participant_id: str, token: str | None, body: CheckAttempt, protocol: Protocol):
    participant = participant_of(session, participant_id, token, record=True)
    return forms.record_check(session=session, participant=participant, body=body, check=protocol.texts.comprehension)


@router.post("/{participant_id}/comprehension", response_model=CheckResult, status_code=status.HTTP_201_CREATED,
             responses={200: {"description": "The same attempt again: stored once"},
                        **documented(*AUTH, (404, NO_CHECK), (409, NOT_CURRENT_ATTEMPT), (409, OTHER_ANSWERS))})
async def post_check(participant_id: str, body: CheckAttempt, token: TokenDep, db: DatabaseDep, protocol: ProtocolDep,
                     response: Response) -> CheckResult:
    """Mark and store one attempt at the comprehension check."""
    passed, created = await db.run(_check, batch=True, participant_id=participant_id, token=token, body=body,
                                   protocol=protocol)
    if not created:
        response.status_code = status.HTTP_200_OK
    return CheckResult(attempt=body.attempt, passed=passed)


def _questionnaire(*, session: Session, participant_id: str, token: str | None, body: QuestionnaireAnswers,
                   protocol: Protocol, trials: dict[str, list[Trial]]):
    participant = participant_of(session, participant_id, token, record=True)
    not_yet = TRIALS_FIRST if participant.n_responses < len(trials[participant.condition]) else None
    return forms.record_questionnaire(session=session, participant=participant, body=body,
                                      questionnaire=protocol.texts.questionnaire, not_yet=not_yet)


@router.post("/{participant_id}/questionnaire", response_model=QuestionnaireStored,
             status_code=status.HTTP_201_CREATED,
             responses={200: {"description": "The same answers again: stored once"},
                        **documented(*AUTH, (404, NO_QUESTIONNAIRE), (409, TRIALS_FIRST), (409, OTHER_ANSWERS))})
async def post_questionnaire(participant_id: str, body: QuestionnaireAnswers, token: TokenDep, db: DatabaseDep,
                             protocol: ProtocolDep, trials: TrialsDep, response: Response) -> QuestionnaireStored:
    """Store the questionnaire's answers (after the last trial); then the trial call gives the completion code."""
    items, created = await db.run(_questionnaire, batch=True, participant_id=participant_id, token=token, body=body,
                                  protocol=protocol, trials=trials)
    if not created:
        response.status_code = status.HTTP_200_OK
    return QuestionnaireStored(items=items)
