"""Registration, the current trial and answers: the participant's side of the API."""

from fastapi import APIRouter, Response, status

from server import participants, responses
from server.config import Settings
from server.deps import DatabaseDep, ProtocolDep, RngDep, SettingsDep, TokenDep, TrialsDep
from server.errors import (ALREADY_PARTICIPATED, BAD_BODY, BAD_TOKEN, NOT_CURRENT, OTHER_PARTICIPANT, OTHER_VALUE,
                           STUDY_DONE, TOO_LARGE, WEAK_TOKEN, documented)
from server.participants import Seat
from server.schemas import Answer, Done, Recorded, Registered, Registration, TrialOut
from study.protocol import Trial

router = APIRouter(prefix="/api/participants", tags=["participants"])
AUTH = ((401, BAD_TOKEN), (403, OTHER_PARTICIPANT))
BODY = ((400, BAD_BODY), (413, TOO_LARGE))
OPTIONAL_BEARER = {"security": [{}, {"HTTPBearer": []}]}


@router.post("", response_model=Registered, status_code=status.HTTP_201_CREATED, openapi_extra=OPTIONAL_BEARER,
             responses={200: {"description": "Resumed: the token's own participant, same body"},
                        **documented(*BODY, (409, ALREADY_PARTICIPATED), (403, OTHER_PARTICIPANT), (422, WEAK_TOKEN))})
async def register(body: Registration, db: DatabaseDep, protocol: ProtocolDep, token: TokenDep,
                   settings: SettingsDep, rng: RngDep, response: Response) -> Registered:
    """Start a participant in the least-filled condition, or resume one (200) with its token (optional)."""
    participant, token, created = await db.run(
        participants.register, kind="assign", body=body, token=token, protocol=protocol,
        active_minutes=settings.active_minutes, rng=rng)
    if not created:
        response.status_code = status.HTTP_200_OK
    return Registered(participant_id=participant.id, token=token, condition=participant.condition,
                      prior_label=participant.prior_label)


def _view(participant: Seat, trials: list[Trial], settings: Settings) -> TrialOut | Done:
    current = responses.current_trial(participant=participant, trials=trials)
    if current is None:
        redirect = settings.prolific_completion_url if participant.platform == "prolific" else None
        return Done(completion_code=participant.completion_code, redirect_url=redirect)
    index, trial = current
    return TrialOut(**trial.model_dump(), index=index, total=len(trials))


@router.get("/{participant_id}/trial", response_model=TrialOut | Done, responses=documented(*AUTH))
async def get_trial(participant_id: str, token: TokenDep, db: DatabaseDep, trials: TrialsDep,
                    settings: SettingsDep) -> TrialOut | Done:
    """The move to answer now, or the completion code once every trial is answered."""
    participant = await db.run(participants.authorise, kind="read", participant_id=participant_id, token=token)
    view = _view(participant, trials[participant.condition], settings)
    if isinstance(view, TrialOut) and participant.shown_index != view.index:  # shown for the first time
        await db.run(responses.mark_shown, participant_id=participant.id, index=view.index)
    return view


@router.post("/{participant_id}/responses", response_model=Recorded, status_code=status.HTTP_201_CREATED,
             responses={200: {"description": "The same answer again: stored once"},
                        **documented(*AUTH, *BODY, (409, OTHER_VALUE), (409, NOT_CURRENT), (409, STUDY_DONE))})
async def post_response(participant_id: str, body: Answer, token: TokenDep, db: DatabaseDep, trials: TrialsDep,
                        settings: SettingsDep, response: Response) -> Recorded:
    """Record the answer to the current trial and return the next one; the same answer again is a harmless retry (200)."""
    participant, stored, created = await db.run(
        responses.answer, participant_id=participant_id, token=token, body=body, trials=trials)
    if not created:
        response.status_code = status.HTTP_200_OK
    mine = trials[participant.condition]
    return Recorded(episode=body.episode, step=body.step, value=stored.value, answered_at=stored.answered_at.isoformat(),
                    remaining=len(mine) - participant.n_responses, next=_view(participant, mine, settings))
