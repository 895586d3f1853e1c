"""Registration, the current trial and answers: the participant's side of the API."""

from fastapi import APIRouter, Response, status

from server import participants, responses
from server import forms
from server.deps import (ParticipantDep, ProtocolDep, ReadSessionDep, RngDep, SessionDep, SettingsDep, TokenDep,
                         TrialsDep)
from server.errors import (ALREADY_PARTICIPATED, BAD_TOKEN, NOT_CURRENT, OTHER_PARTICIPANT, OTHER_VALUE, STUDY_DONE,
                           WEAK_TOKEN, documented)
from server.schemas import (Answer, Done, Eligibility, QuestionnaireDue, Recorded, Registered, Registration,
                            TrialOut)

router = APIRouter(prefix="/api/participants", tags=["participants"])
AUTH = ((401, BAD_TOKEN), (403, OTHER_PARTICIPANT))


@router.post("", response_model=Registered, status_code=status.HTTP_201_CREATED,
             responses={200: {"description": "Resumed: the token's own participant, same body"},
                        **documented((409, ALREADY_PARTICIPATED), (403, OTHER_PARTICIPANT), (422, WEAK_TOKEN))})
def register(body: Registration, session: SessionDep, protocol: ProtocolDep, token: TokenDep,
             settings: SettingsDep, rng: RngDep, response: Response) -> Registered:
    """Start a participant in the least-filled condition, or resume one (200) with its token."""
    participant, token, created = participants.register(
        session=session, body=body, token=token, conditions=protocol.prior_labels, active_minutes=settings.active_minutes, rng=rng,
        cohort=settings.cohort)
    if not created:
        response.status_code = status.HTTP_200_OK
    return Registered(participant_id=participant.id, token=token, condition=participant.condition,
                      prior_label=participant.prior_label, cohort=participant.cohort)


@router.post("/eligibility", response_model=Eligibility,
             responses=documented((409, ALREADY_PARTICIPATED), (422, "a Mechanical Turk preview cannot register")))
def check_eligibility(body: Registration, session: ReadSessionDep, token: TokenDep) -> Eligibility:
    """Before consent: may these platform ids (and this stored token) take part, or resume?"""
    return Eligibility(status=participants.eligibility(session=session, body=body, token=token))


@router.get("/{participant_id}/trial", response_model=TrialOut | QuestionnaireDue | Done, responses=documented(*AUTH))
def get_trial(participant: ParticipantDep, trials: TrialsDep, settings: SettingsDep, protocol: ProtocolDep,
              session: SessionDep) -> TrialOut | QuestionnaireDue | Done:
    """The move to answer now, then the questionnaire (if the protocol has one), then the completion code."""
    mine = trials[participant.condition]
    current = responses.current_trial(participant=participant, trials=mine)
    if current is None:
        if protocol.texts.questionnaire is not None and not forms.questionnaire_done(session=session, participant=participant):
            return QuestionnaireDue()
        return participants.completion(participant, settings.prolific_completion_url)
    index, trial = current
    return TrialOut(**trial.model_dump(), index=index, total=len(mine))


@router.post("/{participant_id}/responses", response_model=Recorded, status_code=status.HTTP_201_CREATED,
             responses={200: {"description": "The same answer again: stored once"},
                        **documented(*AUTH, (409, OTHER_VALUE), (409, NOT_CURRENT), (409, STUDY_DONE))})
def post_response(body: Answer, participant: ParticipantDep, session: SessionDep, trials: TrialsDep,
                  response: Response) -> Recorded:
    """Record the answer to the current trial; the same answer again is a harmless retry (200)."""
    mine = trials[participant.condition]
    row, created = responses.record_response(session=session, participant=participant, body=body, trials=mine)
    if not created:
        response.status_code = status.HTTP_200_OK
    return Recorded(episode=row.episode, step=row.step, value=row.value, answered_at=row.answered_at.isoformat(),
                    remaining=len(mine) - participant.n_responses)
