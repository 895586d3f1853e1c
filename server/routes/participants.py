"""Registration, the current trial and answers: the participant's side of the API."""

from fastapi import APIRouter, Request, Response, status

from server import participants, responses
from server.deps import ParticipantDep, ProtocolDep, SessionDep, TokenDep
from server.schemas import Answer, Done, Recorded, Registered, Registration, TrialOut

router = APIRouter(prefix="/api/participants", tags=["participants"])


@router.post("", response_model=Registered, status_code=status.HTTP_201_CREATED)
def register(body: Registration, session: SessionDep, protocol: ProtocolDep, token: TokenDep,
             request: Request, response: Response) -> Registered:
    """Start a participant in the least-filled condition, or resume one (200) with its token."""
    state = request.app.state
    participant, token, created = participants.register(
        session=session, body=body, token=token, protocol=protocol,
        active_minutes=state.settings.active_minutes, rng=state.rng)
    if not created:
        response.status_code = status.HTTP_200_OK
    return Registered(participant_id=participant.id, token=token, condition=participant.condition,
                      prior_label=participant.prior_label)


@router.get("/{participant_id}/trial", response_model=TrialOut | Done)
def get_trial(participant: ParticipantDep, session: SessionDep, request: Request) -> TrialOut | Done:
    """The move to answer now, or the completion code once every trial is answered."""
    trials = request.app.state.trials[participant.condition]
    current = responses.current_trial(session=session, participant=participant, trials=trials)
    if current is None:
        return Done(completion_code=participant.completion_code)
    index, trial = current
    return TrialOut(**trial.model_dump(), index=index, total=len(trials))


@router.post("/{participant_id}/responses", response_model=Recorded, status_code=status.HTTP_201_CREATED)
def post_response(body: Answer, participant: ParticipantDep, session: SessionDep, request: Request,
                  response: Response) -> Recorded:
    """Record the answer to the current trial; the same answer again is a harmless retry (200)."""
    trials = request.app.state.trials[participant.condition]
    row, created = responses.record_response(session=session, participant=participant, body=body, trials=trials)
    if not created:
        response.status_code = status.HTTP_200_OK
    return Recorded(episode=row.episode, step=row.step, value=row.value, answered_at=row.answered_at.isoformat(),
                    remaining=len(trials) - participant.n_responses)
