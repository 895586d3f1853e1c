"""Registration, the current trial and answers: the participant's side of the API.

Each route's database work runs as one transaction in one worker thread (`db.run`): the
participant's row lock is taken and released there, never held across threads."""

from fastapi import APIRouter, Response, status
from sqlalchemy.orm import Session

from server.core.deps import (
    PARTICIPANT_AUTH,
    DatabaseDep,
    ProtocolDep,
    RngDep,
    SettingsDep,
    TokenDep,
    TrialsDep,
    participant_of,
)
from server.core.errors import (
    ALREADY_PARTICIPATED,
    NOT_CURRENT,
    OPTIONAL_BEARER,
    OTHER_PARTICIPANT,
    OTHER_VALUE,
    STUDY_DONE,
    WEAK_TOKEN,
    documented,
)
from server.dog import responses
from server.dog.schemas import Answer, QuestionnaireDue, Recorded, TrialOut
from server.participants import forms
from server.participants import service as participants
from server.participants.schemas import Done, Eligibility, Registered, Registration
from server.participants.service import ParticipantRecord
from study.dog.protocol import Trial

router = APIRouter(prefix="/api/participants", tags=["participants"])


@router.post("", response_model=Registered, status_code=status.HTTP_201_CREATED, openapi_extra=OPTIONAL_BEARER,
             responses={200: {"description": "Resumed: the token's own participant, same body"},
                        **documented((409, ALREADY_PARTICIPATED), (403, OTHER_PARTICIPANT), (422, WEAK_TOKEN))})
async def register(body: Registration, db: DatabaseDep, protocol: ProtocolDep, token: TokenDep,
                   settings: SettingsDep, rng: RngDep, response: Response) -> Registered:
    """Start a participant in the least-filled condition, or resume one (200) with its token."""
    participant, token, created = await db.run(
        participants.register, kind="assign", batch=True, body=body, token=token, conditions=protocol.prior_labels,
        active_minutes=settings.active_minutes, rng=rng, cohort=settings.cohort)
    if not created:
        response.status_code = status.HTTP_200_OK
    return Registered(participant_id=participant.id, token=token, condition=participant.condition,
                      prior_label=participant.prior_label, cohort=participant.cohort)


@router.post("/eligibility", response_model=Eligibility, openapi_extra=OPTIONAL_BEARER,
             responses=documented((409, ALREADY_PARTICIPATED), (422, "a Mechanical Turk preview cannot register")))
async def check_eligibility(body: Registration, db: DatabaseDep, token: TokenDep) -> Eligibility:
    """Before consent: may these platform ids (and this stored token) take part, or resume?"""
    return Eligibility(status=await db.run(participants.eligibility, kind="read", body=body, token=token))


def _view(*, session: Session, participant_id: str, token: str | None, trials: dict[str, list[Trial]],
          questionnaire: bool, prolific_url: str | None) -> tuple[TrialOut | QuestionnaireDue | Done, bool]:
    """What the participant faces now, and whether it is a trial not marked as shown yet."""
    return _facing(session, participant_of(session, participant_id, token, lock=False), trials, questionnaire,
                   prolific_url)


def _facing(session: Session, participant: ParticipantRecord, trials: dict[str, list[Trial]], questionnaire: bool,
            prolific_url: str | None) -> tuple[TrialOut | QuestionnaireDue | Done, bool]:
    mine = trials[participant.condition]
    current = responses.current_trial(participant=participant, trials=mine)
    if current is None:
        if questionnaire and not forms.questionnaire_done(session=session, participant=participant):
            return QuestionnaireDue(), False
        return participants.completion(participant, prolific_url), False
    index, trial = current
    return TrialOut(**trial.model_dump(), index=index, total=len(mine)), participant.shown_index != index


@router.get("/{participant_id}/trial", response_model=TrialOut | QuestionnaireDue | Done,
            responses=documented(*PARTICIPANT_AUTH))
async def get_trial(participant_id: str, token: TokenDep, db: DatabaseDep, trials: TrialsDep, settings: SettingsDep,
                    protocol: ProtocolDep) -> TrialOut | QuestionnaireDue | Done:
    """The move to answer now, then the questionnaire (if the protocol has one), then the completion code."""
    view, first_time = await db.run(_view, kind="read", participant_id=participant_id, token=token, trials=trials,
                                    questionnaire=protocol.texts.questionnaire is not None,
                                    prolific_url=settings.prolific_completion_url)
    if first_time:  # the first time this trial is served: note when (a write, but only this once)
        await db.run(responses.mark_shown, batch=True, participant_id=participant_id, index=view.index)
    return view


def _answer(*, session: Session, participant_id: str, token: str | None, body: Answer, trials: dict[str, list[Trial]],
            questionnaire: bool, prolific_url: str | None):
    """Record the answer and, in the same transaction, serve what comes next (noting when a trial is first shown)."""
    participant = participant_of(session, participant_id, token)
    mine = trials[participant.condition]
    row, created, participant = responses.record_response(session=session, participant=participant, body=body,
                                                          trials=mine, next_shown=True)
    following, first_time = _facing(session, participant, trials, questionnaire, prolific_url)
    if first_time:  # only for a retry: a new answer notes the trial it serves next itself
        responses.mark_shown(session=session, participant_id=participant.id, index=following.index)
    return Recorded(episode=row.episode, step=row.step, value=row.value, answered_at=row.answered_at.isoformat(),
                    remaining=len(mine) - participant.n_responses, next=following), created


@router.post("/{participant_id}/responses", response_model=Recorded, status_code=status.HTTP_201_CREATED,
             responses={200: {"description": "The same answer again: stored once"},
                        **documented(*PARTICIPANT_AUTH, (409, OTHER_VALUE), (409, NOT_CURRENT), (409, STUDY_DONE))})
async def post_response(participant_id: str, body: Answer, token: TokenDep, db: DatabaseDep, trials: TrialsDep,
                        settings: SettingsDep, protocol: ProtocolDep, response: Response) -> Recorded:
    """Record the answer to the current trial and return what comes next (as GET .../trial would);
    the same answer again is a harmless retry (200)."""
    recorded, created = await db.run(_answer, batch=True, participant_id=participant_id, token=token, body=body,
                                     trials=trials, questionnaire=protocol.texts.questionnaire is not None,
                                     prolific_url=settings.prolific_completion_url)
    if not created:
        response.status_code = status.HTTP_200_OK
    return recorded
