"""Registration, the current trial and answers: the participant's side of the API."""

from fastapi import APIRouter, Response, status

from server import participants, responses
from server.deps import ParticipantDep, ProtocolDep, RngDep, SessionDep, SettingsDep, TokenDep, TrialsDep
from server.errors import (ALREADY_PARTICIPATED, BAD_TOKEN, NOT_CURRENT, OTHER_PARTICIPANT, OTHER_VALUE, STUDY_DONE,
                           WEAK_TOKEN, documented)
from server.schemas import Answer, Done, Recorded, Registered, Registration, TrialOut

router = APIRouter(prefix="/api/participants", tags=["participants"])
AUTH = ((401, BAD_TOKEN), (403, OTHER_PARTICIPANT))


@router.post("", response_model=Registered, status_code=status.HTTP_201_CREATED,
             responses={200: {"description": "Resumed: the token's own participant, same body"},
                        **documented((409, ALREADY_PARTICIPATED), (403, OTHER_PARTICIPANT), (422, WEAK_TOKEN))})
def register(body: Registration, session: SessionDep, protocol: ProtocolDep, token: TokenDep,
             settings: SettingsDep, rng: RngDep, response: Response) -> Registered:
    """Start a participant in the least-filled condition, or resume one (200) with its token."""
    participant, token, created = participants.register(
        session=session, body=body, token=token, protocol=protocol, active_minutes=settings.active_minutes, rng=rng)
    if not created:
        response.status_code = status.HTTP_200_OK
    return Registered(participant_id=participant.id, token=token, condition=participant.condition,
                      prior_label=participant.prior_label)


@router.get("/{participant_id}/trial", response_model=TrialOut | Done, responses=documented(*AUTH))
def get_trial(participant: ParticipantDep, trials: TrialsDep, settings: SettingsDep) -> TrialOut | Done:
    """The move to answer now, or the completion code once every trial is answered."""
    mine = trials[participant.condition]
    current = responses.current_trial(participant=participant, trials=mine)
    if current is None:
        redirect = settings.prolific_completion_url if participant.platform == "prolific" else None
        return Done(completion_code=participant.completion_code, redirect_url=redirect)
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
