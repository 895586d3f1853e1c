"""The robot study's participant side: its texts, registration, the phases, the test, the questionnaire."""

from fastapi import APIRouter, BackgroundTasks, Query, Request, Response, status

from server.deps import (ReadSessionDep, RngDep, RobotParticipantDep, RobotProtocolDep, RobotReaderDep, SessionDep,
                         SettingsDep, TokenDep)
from server.errors import (ALREADY_PARTICIPATED, BAD_TOKEN, NO_QUESTIONNAIRE, OTHER_ANSWERS, OTHER_PARTICIPANT,
                           OTHER_STUDY, WEAK_TOKEN, documented)
from server.robot import service
from server.robot.schemas import RobotRegistered, RobotRegistration, RobotState, RobotStudyOut, TestEpisodes
from server.schemas import QuestionnaireAnswers, QuestionnaireStored

router = APIRouter(prefix="/api/robot-study", tags=["robot study"])
AUTH = ((401, BAD_TOKEN), (403, OTHER_PARTICIPANT), (403, OTHER_STUDY))


@router.get("", response_model=RobotStudyOut)
def get_study(protocol: RobotProtocolDep) -> RobotStudyOut:
    """The page's texts and the study's figures (the algorithms stay blind)."""
    return RobotStudyOut(behavior=protocol.behavior, objects=protocol.objects, budget_seconds=protocol.budget_seconds,
                         practice_seconds=protocol.practice_seconds, test_episodes=protocol.test_episodes,
                         playback_speed=protocol.playback_speed, texts=protocol.page_texts())


@router.post("/participants", response_model=RobotRegistered, status_code=status.HTTP_201_CREATED,
             responses={200: {"description": "Resumed: the token's own participant, same body"},
                        **documented((409, ALREADY_PARTICIPATED), (403, OTHER_PARTICIPANT), (422, WEAK_TOKEN),
                                     (422, service.OWN_BUDGET))})
def register(body: RobotRegistration, session: SessionDep, protocol: RobotProtocolDep, token: TokenDep,
             settings: SettingsDep, rng: RngDep, response: Response) -> RobotRegistered:
    """Start a participant on the least-filled algorithm (not told), with their practice robot; or resume (200)."""
    participant, token, created = service.register(session=session, body=body, token=token, protocol=protocol,
                                                   active_minutes=settings.active_minutes, rng=rng,
                                                   cohort=settings.cohort)
    if not created:
        response.status_code = status.HTTP_200_OK
    return RobotRegistered(participant_id=participant.id, token=token, cohort=participant.cohort)


def _state(session, participant, token, protocol, settings) -> RobotState:
    return RobotState(**service.state(session=session, participant=participant, token=token, protocol=protocol,
                                      prolific_completion_url=settings.prolific_completion_url))


@router.get("/participants/{participant_id}", response_model=RobotState, responses=documented(*AUTH))
def get_state(participant: RobotReaderDep, session: ReadSessionDep, token: TokenDep, protocol: RobotProtocolDep,
              settings: SettingsDep) -> RobotState:
    """Where the participant is: the page resumes from this."""
    return _state(session, participant, token, protocol, settings)


@router.post("/participants/{participant_id}/training", response_model=RobotState,
             responses=documented(*AUTH, (409, service.PRACTICE_NOT_OVER)))
def start_training(participant: RobotParticipantDep, session: SessionDep, token: TokenDep,
                   protocol: RobotProtocolDep, settings: SettingsDep) -> RobotState:
    """After the practice: the training robot, learning with the assigned algorithm, and its budget."""
    service.start_training(session=session, participant=participant, token=token)
    return _state(session, participant, token, protocol, settings)


@router.post("/participants/{participant_id}/test", response_model=RobotState,
             responses=documented(*AUTH, (409, service.PRACTICE_FIRST), (409, service.TRAINING_NOT_OVER)))
def start_test(participant: RobotParticipantDep, session: SessionDep, token: TokenDep, protocol: RobotProtocolDep,
               settings: SettingsDep, request: Request, background: BackgroundTasks) -> RobotState:
    """Once the training budget is spent: test the robot (computed as it is watched), then measure its curve."""
    service.start_test(session=session, participant=participant)
    background.add_task(request.app.state.robot_jobs.kick, participant.id)  # after the commit
    return _state(session, participant, token, protocol, settings)


@router.get("/participants/{participant_id}/test", response_model=TestEpisodes, responses=documented(*AUTH))
def get_test(participant: RobotReaderDep, session: ReadSessionDep, request: Request, background: BackgroundTasks,
             first: int = Query(0, ge=0, le=1000, description="The first episode wanted.")) -> TestEpisodes:
    """The test episodes computed so far (from `first` on), to replay; the score once all are done."""
    state = service.test_progress(session=session, participant=participant)
    jobs = request.app.state.robot_jobs
    if state["testing"] and not jobs.busy(participant.id):  # e.g. the server restarted mid-test
        background.add_task(jobs.kick, participant.id)
    return TestEpisodes(episodes=service.test_episodes(session=session, participant=participant, first=first),
                        total=state["total"], score=state["score"])


@router.post("/participants/{participant_id}/questionnaire", response_model=QuestionnaireStored,
             status_code=status.HTTP_201_CREATED,
             responses={200: {"description": "The same answers again: stored once"},
                        **documented(*AUTH, (404, NO_QUESTIONNAIRE), (409, service.TEST_FIRST), (409, OTHER_ANSWERS))})
def post_questionnaire(body: QuestionnaireAnswers, participant: RobotParticipantDep, session: SessionDep,
                       protocol: RobotProtocolDep, response: Response) -> QuestionnaireStored:
    """The questionnaire's answers after the test; then the state carries the debrief and the completion code."""
    items, created = service.record_questionnaire(session=session, participant=participant, body=body,
                                                  protocol=protocol)
    if not created:
        response.status_code = status.HTTP_200_OK
    return QuestionnaireStored(items=items)
