"""The robot study's participant side: its texts, registration, the phases, the test, the questionnaire.

Each route's database work is one transaction in one worker thread (`db.run`), the
participant found inside it (`participant_of`), so no lock outlives its thread call."""

from fastapi import APIRouter, BackgroundTasks, Query, Request, Response, status
from sqlalchemy.orm import Session

from server.core.deps import (
    PARTICIPANT_AUTH,
    DatabaseDep,
    RngDep,
    RobotProtocolDep,
    SettingsDep,
    StudiesDep,
    TokenDep,
    participant_of,
    served_of,
)
from server.core.errors import (
    ALREADY_PARTICIPATED,
    NO_QUESTIONNAIRE,
    OPTIONAL_BEARER,
    OTHER_ANSWERS,
    OTHER_PARTICIPANT,
    OTHER_STUDY,
    WEAK_TOKEN,
    documented,
)
from server.participants import forms
from server.participants import service as participants
from server.participants.form_routes import narrow_answers
from server.participants.schemas import QuestionnaireAnswers, QuestionnaireStored
from server.robot_study import service
from server.robot_study.schemas import (
    RobotRegistered,
    RobotRegistration,
    RobotState,
    RobotStudyOut,
    TestEpisodes,
)
from server.studies.service import StudyProtocols, study_of_kind
from study.robot_study.protocol import RobotProtocol

DEFAULT = "robot"
"""The study /api/robot-study registers in (/robot-study/'s): the default robot study."""
router = APIRouter(prefix="/api/robot-study", tags=["robot study"])


def document_questionnaire(spec: dict, protocol: RobotProtocol) -> dict:
    """The OpenAPI document with the questionnaire's answers as this protocol's questionnaire takes them."""
    if protocol.texts.questionnaire is not None:
        narrow_answers(spec, f"{router.prefix}/participants/{{participant_id}}/questionnaire",
                       forms.questionnaire_schema(protocol.texts.questionnaire))
    return spec


def study_out(protocol: RobotProtocol) -> dict:
    """What the page renders of a robot study's protocol (RobotStudyOut's fields)."""
    return dict(behavior=protocol.behavior, objects=protocol.objects, budget_seconds=protocol.budget_seconds,
                practice_seconds=protocol.practice_seconds, test_episodes=protocol.test_episodes,
                playback_speed=protocol.playback_speed, credit_indicator=protocol.credit_indicator,
                texts=protocol.page_texts())


@router.get("", response_model=RobotStudyOut)
async def get_study(protocol: RobotProtocolDep) -> RobotStudyOut:
    """The page's texts and the study's figures (the algorithms stay blind)."""
    return RobotStudyOut(**study_out(protocol))



def register_in(*, session: Session, slug: str, body: RobotRegistration, token: str | None, studies: StudyProtocols,
                active_minutes: float, rng, cohort: str):
    """Register in the robot study `slug` (its algorithms, exclusions and status): service.register."""
    study = study_of_kind(session=session, slug=slug, kind="robot")
    return service.register(session=session, body=body, token=token, protocol=studies.served(study).protocol,
                            active_minutes=active_minutes, rng=rng, cohort=cohort, study=slug,
                            excluded=study.exclude_studies, status=study.status)


REGISTER_RESPONSES = {200: {"description": "Resumed: the token's own participant, same body"},
                      **documented((409, ALREADY_PARTICIPATED), (403, OTHER_PARTICIPANT), (403, OTHER_STUDY),
                                   (422, WEAK_TOKEN), (422, service.OWN_BUDGET),
                                   *((409, d) for d in participants.NEW_REFUSED.values()))}


async def registered(db, slug: str, body: RobotRegistration, token: str | None, studies: StudyProtocols, settings,
                     rng, response: Response) -> RobotRegistered:
    """The registration's answer (201 new, 200 resumed), for the default robot study's route and every robot study's."""
    participant, token, created = await db.run(register_in, kind="assign", batch=True, slug=slug, body=body,
                                               token=token, studies=studies, active_minutes=settings.active_minutes,
                                               rng=rng, cohort=settings.cohort)
    if not created:
        response.status_code = status.HTTP_200_OK
    return RobotRegistered(participant_id=participant.id, token=token, cohort=participant.cohort)


@router.post("/participants", response_model=RobotRegistered, status_code=status.HTTP_201_CREATED,
             openapi_extra=OPTIONAL_BEARER, responses=REGISTER_RESPONSES)
async def register(body: RobotRegistration, db: DatabaseDep, studies: StudiesDep, token: TokenDep,
                   settings: SettingsDep, rng: RngDep, response: Response) -> RobotRegistered:
    """Start a participant of the default robot study on the least-filled algorithm (not told), with their
    practice robot; or resume (200)."""
    return await registered(db, DEFAULT, body, token, studies, settings, rng, response)


def _state(session: Session, participant, token: str, protocol: RobotProtocol, prolific_url: str | None) -> RobotState:
    return RobotState(**service.state(session=session, participant=participant, token=token, protocol=protocol,
                                      prolific_completion_url=prolific_url))


def _then_state(step):
    """Work for db.run: find the participant (locked), take `step`, and answer the new state."""

    def work(*, session: Session, participant_id: str, token: str | None, studies: StudyProtocols,
             prolific_url: str | None) -> RobotState:
        participant = participant_of(session, participant_id, token, "robot")
        protocol = served_of(session, studies, participant).protocol
        if step is not None:
            step(session=session, participant=participant, token=token, protocol=protocol)
        return _state(session, participant, token, protocol, prolific_url)

    return work


def _read_state(*, session: Session, participant_id: str, token: str | None, studies: StudyProtocols,
                prolific_url: str | None) -> RobotState:
    participant = participant_of(session, participant_id, token, "robot", lock=False)
    protocol = served_of(session, studies, participant).protocol
    return _state(session, participant, token, protocol, prolific_url)


@router.get("/participants/{participant_id}", response_model=RobotState, responses=documented(*PARTICIPANT_AUTH))
async def get_state(participant_id: str, db: DatabaseDep, token: TokenDep, studies: StudiesDep,
                    settings: SettingsDep) -> RobotState:
    """Where the participant is: the page resumes from this."""
    return await db.run(_read_state, kind="read", participant_id=participant_id, token=token, studies=studies,
                        prolific_url=settings.prolific_completion_url)


_TRAINING = _then_state(service.start_training)
_TEST = _then_state(lambda *, session, participant, token, protocol: service.start_test(session=session,
                                                                                       participant=participant))


@router.post("/participants/{participant_id}/training", response_model=RobotState,
             responses=documented(*PARTICIPANT_AUTH, (409, service.PRACTICE_NOT_OVER)))
async def start_training(participant_id: str, db: DatabaseDep, token: TokenDep, studies: StudiesDep,
                         settings: SettingsDep) -> RobotState:
    """After the practice: the training robot, learning with the assigned algorithm, and its budget."""
    return await db.run(_TRAINING, participant_id=participant_id, token=token, studies=studies,
                        prolific_url=settings.prolific_completion_url)


@router.post("/participants/{participant_id}/test", response_model=RobotState,
             responses=documented(*PARTICIPANT_AUTH, (409, service.PRACTICE_FIRST), (409, service.TRAINING_NOT_OVER)))
async def start_test(participant_id: str, db: DatabaseDep, token: TokenDep, studies: StudiesDep,
                     settings: SettingsDep, request: Request, background: BackgroundTasks) -> RobotState:
    """Once the training budget is spent: test the robot (computed as it is watched), then measure its curve."""
    state = await db.run(_TEST, participant_id=participant_id, token=token, studies=studies,
                         prolific_url=settings.prolific_completion_url)
    background.add_task(request.app.state.robot_jobs.kick, participant_id)  # after the commit
    return state


def _test(*, session: Session, participant_id: str, token: str | None, first: int) -> tuple[dict, list[dict]]:
    participant = participant_of(session, participant_id, token, "robot", lock=False)
    return (service.test_progress(session=session, participant=participant),
            service.test_episodes(session=session, participant=participant, first=first))


@router.get("/participants/{participant_id}/test", response_model=TestEpisodes, responses=documented(*PARTICIPANT_AUTH))
async def get_test(participant_id: str, db: DatabaseDep, token: TokenDep, request: Request,
                   background: BackgroundTasks,
                   first: int = Query(0, ge=0, le=1000, description="The first episode wanted.")) -> TestEpisodes:
    """The test episodes computed so far (from `first` on), to replay; the score once all are done."""
    state, episodes = await db.run(_test, kind="read", participant_id=participant_id, token=token, first=first)
    jobs = request.app.state.robot_jobs
    if state["testing"] and not jobs.busy(participant_id):  # e.g. the server restarted mid-test
        background.add_task(jobs.kick, participant_id)
    return TestEpisodes(episodes=episodes, total=state["total"], score=state["score"])


def _questionnaire(*, session: Session, participant_id: str, token: str | None, body: QuestionnaireAnswers,
                   studies: StudyProtocols) -> tuple[int, bool]:
    participant = participant_of(session, participant_id, token, "robot")
    protocol = served_of(session, studies, participant).protocol
    return service.record_questionnaire(session=session, participant=participant, body=body, protocol=protocol)


@router.post("/participants/{participant_id}/questionnaire", response_model=QuestionnaireStored,
             status_code=status.HTTP_201_CREATED,
             responses={200: {"description": "The same answers again: stored once"},
                        **documented(*PARTICIPANT_AUTH, (404, NO_QUESTIONNAIRE), (409, service.TEST_FIRST), (409, OTHER_ANSWERS),
                                    *((422, d) for d in forms.QUESTIONNAIRE_REFUSALS))})
async def post_questionnaire(participant_id: str, body: QuestionnaireAnswers, db: DatabaseDep, token: TokenDep,
                             studies: StudiesDep, response: Response) -> QuestionnaireStored:
    """The questionnaire's answers after the test; then the state carries the debrief and the completion code."""
    items, created = await db.run(_questionnaire, participant_id=participant_id, token=token, body=body,
                                  studies=studies)
    if not created:
        response.status_code = status.HTTP_200_OK
    return QuestionnaireStored(items=items)
