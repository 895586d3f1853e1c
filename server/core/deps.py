"""The only home of request dependencies: the database, settings, protocol, tokens and admin auth.

Every dependency here is `async def` and does no I/O, so none of them takes a worker
thread: the one thread a request uses is the one its transaction runs in (see
`server.core.transactions`). Routes find their participant inside that transaction
(`participant_of`), so the row lock it takes is released by the same thread's commit.
"""

from __future__ import annotations

import random
import secrets
from typing import Annotated

from fastapi import Depends, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from sqlalchemy.orm import Session

from server.core.config import Settings
from server.core.errors import (
    ADMIN_ONLY,
    BAD_TOKEN,
    OTHER_PARTICIPANT,
    OTHER_STUDY,
    STUDY_CLOSED,
    Conflict,
    Forbidden,
    Unauthorized,
)
from server.core.transactions import Database
from server.participants.service import ParticipantRecord, find_by_token
from server.studies.service import Served, StudyProtocols, get_study
from study.dog.protocol import Protocol, Trial
from study.robot_study.protocol import RobotProtocol

bearer = HTTPBearer(auto_error=False)


async def get_database(request: Request) -> Database:
    return request.app.state.database


async def get_settings(request: Request) -> Settings:
    return request.app.state.settings


async def get_protocol(request: Request) -> Protocol:
    return request.app.state.protocol


async def get_robot_protocol(request: Request) -> RobotProtocol:
    return request.app.state.robot_protocol


async def get_trials(request: Request) -> dict[str, list[Trial]]:
    """Each condition's trials, computed once per app."""
    return request.app.state.trials


async def get_rng(request: Request) -> random.Random:
    return request.app.state.rng


async def get_studies(request: Request) -> StudyProtocols:
    return request.app.state.studies


async def get_token(credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)]) -> str | None:
    return credentials.credentials if credentials is not None else None


DatabaseDep = Annotated[Database, Depends(get_database)]
SettingsDep = Annotated[Settings, Depends(get_settings)]
ProtocolDep = Annotated[Protocol, Depends(get_protocol)]
RobotProtocolDep = Annotated[RobotProtocol, Depends(get_robot_protocol)]
TrialsDep = Annotated[dict[str, list[Trial]], Depends(get_trials)]
RngDep = Annotated[random.Random, Depends(get_rng)]
TokenDep = Annotated[str | None, Depends(get_token)]
StudiesDep = Annotated[StudyProtocols, Depends(get_studies)]


PARTICIPANT_AUTH = ((401, BAD_TOKEN), (403, OTHER_PARTICIPANT), (403, OTHER_STUDY), (409, STUDY_CLOSED))
"""What `participant_of` refuses with, for a route's documented responses."""


def participant_of(session: Session, participant_id: str, token: str | None, kind: str = "dog",
                   lock: bool = True) -> ParticipantRecord:
    """The participant the path names, if the bearer token is theirs and their study is of this kind (401
    unknown, 403 someone else's or another kind's study's; 409 their study is closed and they had not finished).

    `lock`: its row stays locked until this transaction commits, so one participant's answers are
    decided in turn; call it inside the work `Database.run` runs, never across requests' threads."""
    participant = find_by_token(session=session, token=token, lock=lock) if token else None
    if participant is None:
        raise Unauthorized(BAD_TOKEN)
    if participant.id != participant_id:
        raise Forbidden(OTHER_PARTICIPANT)
    study = get_study(session=session, slug=participant.study)
    if study.kind != kind:
        raise Forbidden(OTHER_STUDY)
    if study.status == "closed" and participant.status != "completed":
        raise Conflict(STUDY_CLOSED)
    return participant


def is_admin(request: Request, token: str | None) -> bool:
    """Whether the bearer token is the admin token (compared in constant time)."""
    return token is not None and secrets.compare_digest(token.encode(), request.app.state.admin_token.encode())


def served_of(session: Session, studies: StudyProtocols, participant: ParticipantRecord) -> Served:
    """The participant's study as served: its protocol and trials (after participant_of)."""
    return studies.served(get_study(session=session, slug=participant.study))


async def require_admin(request: Request, token: TokenDep) -> None:
    if not is_admin(request, token):
        raise Unauthorized(ADMIN_ONLY)
