"""The only home of request dependencies: sessions, settings, protocol, participant and admin auth."""

from __future__ import annotations

import random
import secrets
from collections.abc import Iterator
from typing import Annotated

from fastapi import Depends, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from sqlalchemy.orm import Session

from server.config import Settings
from server.errors import ADMIN_ONLY, BAD_TOKEN, OTHER_PARTICIPANT, OTHER_STUDY, Forbidden, Unauthorized
from server.models import Participant
from server.participants import find_by_token
from study.protocol import Protocol, Trial
from study.robot_study.protocol import RobotProtocol

bearer = HTTPBearer(auto_error=False)


def get_session(request: Request) -> Iterator[Session]:
    """One transaction per request, committed before the response is sent (scope="function"):
    a client that got its 201 can rely on the answer being on disk."""
    with request.app.state.session_factory() as session, session.begin():
        yield session


def get_read_session(request: Request) -> Iterator[Session]:
    """A transaction that takes no write lock: exports and health checks."""
    with request.app.state.read_session_factory() as session, session.begin():
        yield session


def get_settings(request: Request) -> Settings:
    return request.app.state.settings


def get_protocol(request: Request) -> Protocol:
    return request.app.state.protocol


def get_robot_protocol(request: Request) -> RobotProtocol:
    return request.app.state.robot_protocol


def get_trials(request: Request) -> dict[str, list[Trial]]:
    """Each condition's trials, computed once per app."""
    return request.app.state.trials


def get_rng(request: Request) -> random.Random:
    return request.app.state.rng


def get_token(credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)]) -> str | None:
    return credentials.credentials if credentials is not None else None


SessionDep = Annotated[Session, Depends(get_session, scope="function")]
ReadSessionDep = Annotated[Session, Depends(get_read_session, scope="function")]
SettingsDep = Annotated[Settings, Depends(get_settings)]
ProtocolDep = Annotated[Protocol, Depends(get_protocol)]
RobotProtocolDep = Annotated[RobotProtocol, Depends(get_robot_protocol)]
TrialsDep = Annotated[dict[str, list[Trial]], Depends(get_trials)]
RngDep = Annotated[random.Random, Depends(get_rng)]
TokenDep = Annotated[str | None, Depends(get_token)]


def _participant(participant_id: str, session: Session, token: str | None, study: str, lock: bool = True) -> Participant:
    participant = find_by_token(session=session, token=token, lock=lock) if token else None
    if participant is None:
        raise Unauthorized(BAD_TOKEN)
    if participant.id != participant_id:
        raise Forbidden(OTHER_PARTICIPANT)
    if participant.study != study:
        raise Forbidden(OTHER_STUDY)
    return participant


def get_participant(participant_id: str, session: SessionDep, token: TokenDep) -> Participant:
    """The dog study's participant the path names, if the bearer token is theirs (401 unknown, 403 someone
    else's or the robot study's).

    Its row stays locked for the request, so one participant's answers are decided in turn."""
    return _participant(participant_id, session, token, "dog")


def get_robot_participant(participant_id: str, session: SessionDep, token: TokenDep) -> Participant:
    """The robot study's participant the path names, as get_participant does for the dog study's."""
    return _participant(participant_id, session, token, "robot")


def get_robot_reader(participant_id: str, session: ReadSessionDep, token: TokenDep) -> Participant:
    """The same participant for a request that only reads (no write lock: the page polls its test)."""
    return _participant(participant_id, session, token, "robot", lock=False)


def require_admin(request: Request, token: TokenDep) -> None:
    if token is None or not secrets.compare_digest(token.encode(), request.app.state.admin_token.encode()):
        raise Unauthorized(ADMIN_ONLY)


ParticipantDep = Annotated[Participant, Depends(get_participant)]
RobotParticipantDep = Annotated[Participant, Depends(get_robot_participant)]
RobotReaderDep = Annotated[Participant, Depends(get_robot_reader)]
