"""Registration, the current trial and answers: the participant's side of the API.

Each route's database work runs as one transaction in one worker thread (`db.run`): the
participant's row lock is taken and released there, never held across threads."""

from fastapi import APIRouter, Response, status
from sqlalchemy.orm import Session

from server.core.deps import (
    PARTICIPANT_AUTH,
    DatabaseDep,
    RngDep,
    SettingsDep,
    StudiesDep,
    TokenDep,
    participant_of,
    served_of,
)
from server.core.errors import (
    ALREADY_PARTICIPATED,
    NOT_CURRENT,
    OPTIONAL_BEARER,
    OTHER_PARTICIPANT,
    OTHER_STUDY,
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
from server.studies.service import StudyProtocols, study_of_kind
from study.dog.protocol import Trial

DEFAULT = "dog"
"""The study /api/participants registers in (/study/'s): the default dog study."""

router = APIRouter(prefix="/api/participants", tags=["participants"])


def register_in(*, session: Session, slug: str, body: Registration, token: str | None, studies: StudyProtocols,
                active_minutes: float, rng, cohort: str):
    """Register in the dog study `slug` (its conditions, exclusions and status): participants.register."""
    study = study_of_kind(session=session, slug=slug, kind="dog")
    return participants.register(session=session, body=body, token=token,
                                 conditions=studies.served(study).protocol.prior_labels, active_minutes=active_minutes,
                                 rng=rng, cohort=cohort, study=slug, excluded=study.exclude_studies,
                                 status=study.status)


def eligibility_in(*, session: Session, slug: str, body: Registration, token: str | None) -> str:
    study = study_of_kind(session=session, slug=slug, kind="dog")
    return participants.eligibility(session=session, body=body, token=token, study=slug,
                                    excluded=study.exclude_studies, status=study.status)



REGISTER_RESPONSES = {200: {"description": "Resumed: the token's own participant, same body"},
                      **documented((409, ALREADY_PARTICIPATED), (403, OTHER_PARTICIPANT), (403, OTHER_STUDY),
                                   (422, WEAK_TOKEN), *((409, d) for d in participants.NEW_REFUSED.values()))}


async def registered(db, slug: str, body: Registration, token: str | None, studies: StudyProtocols, settings, rng,
                     response: Response) -> Registered:
    """The registration's answer (201 new, 200 resumed), for the default dog study's route and every dog study's."""
    participant, token, created = await db.run(
        register_in, kind="assign", batch=True, slug=slug, body=body, token=token, studies=studies,
        active_minutes=settings.active_minutes, rng=rng, cohort=settings.cohort)
    if not created:
        response.status_code = status.HTTP_200_OK
    return Registered(participant_id=participant.id, token=token, condition=participant.condition,
                      prior_label=participant.prior_label, cohort=participant.cohort)


@router.post("", response_model=Registered, status_code=status.HTTP_201_CREATED, openapi_extra=OPTIONAL_BEARER,
             responses=REGISTER_RESPONSES)
async def register(body: Registration, db: DatabaseDep, studies: StudiesDep, token: TokenDep,
                   settings: SettingsDep, rng: RngDep, response: Response) -> Registered:
    """Start a participant of the default dog study in the least-filled condition, or resume one (200) with its token."""
    return await registered(db, DEFAULT, body, token, studies, settings, rng, response)


@router.post("/eligibility", response_model=Eligibility, openapi_extra=OPTIONAL_BEARER,
             responses=documented((409, ALREADY_PARTICIPATED), (422, "a Mechanical Turk preview cannot register"),
                                  *((409, d) for d in participants.NEW_REFUSED.values())))
async def check_eligibility(body: Registration, db: DatabaseDep, token: TokenDep) -> Eligibility:
    """Before consent: may these platform ids (and this stored token) take part in the default dog study, or resume?"""
    return Eligibility(status=await db.run(eligibility_in, kind="read", slug=DEFAULT, body=body, token=token))


def _view(*, session: Session, participant_id: str, token: str | None, studies: StudyProtocols,
          prolific_url: str | None) -> tuple[TrialOut | QuestionnaireDue | Done, bool]:
    """What the participant faces now, and whether it is a trial not marked as shown yet."""
    participant = participant_of(session, participant_id, token, lock=False)
    served = served_of(session, studies, participant)
    return _facing(session, participant, served.trials, served.protocol.texts.questionnaire is not None, prolific_url)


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
async def get_trial(participant_id: str, token: TokenDep, db: DatabaseDep, studies: StudiesDep,
                    settings: SettingsDep) -> TrialOut | QuestionnaireDue | Done:
    """The move to answer now, then the questionnaire (if the protocol has one), then the completion code."""
    view, first_time = await db.run(_view, kind="read", participant_id=participant_id, token=token, studies=studies,
                                    prolific_url=settings.prolific_completion_url)
    if first_time:  # the first time this trial is served: note when (a write, but only this once)
        await db.run(responses.mark_shown, batch=True, participant_id=participant_id, index=view.index)
    return view


def _answer(*, session: Session, participant_id: str, token: str | None, body: Answer, studies: StudyProtocols,
            prolific_url: str | None):
    """Record the answer and, in the same transaction, serve what comes next (noting when a trial is first shown)."""
    participant = participant_of(session, participant_id, token)
    served = served_of(session, studies, participant)
    trials, questionnaire = served.trials, served.protocol.texts.questionnaire is not None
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
async def post_response(participant_id: str, body: Answer, token: TokenDep, db: DatabaseDep, studies: StudiesDep,
                        settings: SettingsDep, response: Response) -> Recorded:
    """Record the answer to the current trial and return what comes next (as GET .../trial would);
    the same answer again is a harmless retry (200)."""
    recorded, created = await db.run(_answer, batch=True, participant_id=participant_id, token=token, body=body,
                                     studies=studies, prolific_url=settings.prolific_completion_url)
    if not created:
        response.status_code = status.HTTP_200_OK
    return recorded
