"""The comprehension check and the questionnaire: the participant's answers besides the trials."""

from fastapi import APIRouter, Response, status

from server import forms
from server.deps import ParticipantDep, ProtocolDep, SessionDep, TrialsDep
from server.errors import (BAD_TOKEN, NO_CHECK, NO_QUESTIONNAIRE, NOT_CURRENT_ATTEMPT, OTHER_ANSWERS,
                           OTHER_PARTICIPANT, TRIALS_FIRST, documented)
from server.schemas import CheckAttempt, CheckResult, QuestionnaireAnswers, QuestionnaireStored

router = APIRouter(prefix="/api/participants", tags=["participants"])
AUTH = ((401, BAD_TOKEN), (403, OTHER_PARTICIPANT))


@router.post("/{participant_id}/comprehension", response_model=CheckResult, status_code=status.HTTP_201_CREATED,
             responses={200: {"description": "The same attempt again: stored once"},
                        **documented(*AUTH, (404, NO_CHECK), (409, NOT_CURRENT_ATTEMPT), (409, OTHER_ANSWERS))})
def post_check(body: CheckAttempt, participant: ParticipantDep, session: SessionDep, protocol: ProtocolDep,
               response: Response) -> CheckResult:
    """Mark and store one attempt at the comprehension check."""
    passed, created = forms.record_check(session=session, participant=participant, body=body,
                                         check=protocol.texts.comprehension)
    if not created:
        response.status_code = status.HTTP_200_OK
    return CheckResult(attempt=body.attempt, passed=passed)


@router.post("/{participant_id}/questionnaire", response_model=QuestionnaireStored,
             status_code=status.HTTP_201_CREATED,
             responses={200: {"description": "The same answers again: stored once"},
                        **documented(*AUTH, (404, NO_QUESTIONNAIRE), (409, TRIALS_FIRST), (409, OTHER_ANSWERS))})
def post_questionnaire(body: QuestionnaireAnswers, participant: ParticipantDep, session: SessionDep,
                       protocol: ProtocolDep, trials: TrialsDep, response: Response) -> QuestionnaireStored:
    """Store the questionnaire's answers (after the last trial); then the trial call gives the completion code."""
    items, created = forms.record_questionnaire(session=session, participant=participant, body=body,
                                                questionnaire=protocol.texts.questionnaire,
                                                not_yet=TRIALS_FIRST if participant.n_responses < len(trials[participant.condition])
                                                else None)
    if not created:
        response.status_code = status.HTTP_200_OK
    return QuestionnaireStored(items=items)
