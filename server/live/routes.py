"""Live training sessions: create one, read its state, and drive it over a WebSocket (docs/live.md)."""

import ipaddress

from fastapi import APIRouter, Request, WebSocket, status
from sqlalchemy.orm import Session

from server.core.deps import DatabaseDep, TokenDep, bearer, is_admin
from server.core.errors import BAD_TOKEN, NotFound, Unauthorized, documented
from server.live import store
from server.live.schemas import (
    LIVE_CREATE,
    LIVE_CREATE_ADMIN,
    UNKNOWN_LIVE,
    LiveCreate,
    LiveCreated,
    LiveStatus,
)
from server.participants.service import find_by_token

router = APIRouter(tags=["live"])


def _loopback(address) -> bool:
    try:
        return address is not None and ipaddress.ip_address(address[0]).is_loopback
    except ValueError:
        return False


def check_may_create(request: Request, session: Session, token: str | None) -> None:
    """COACHLAB_LIVE_CREATE: open, open on loopback (auto), the admin's or a participant's token, the admin's only."""
    rule = request.app.state.settings.live_create
    if rule == "open" or (rule == "auto" and _loopback(request.scope.get("server")) and _loopback(request.scope.get("client"))):
        return
    if is_admin(request, token):
        return
    if rule == "admin":
        raise Unauthorized(LIVE_CREATE_ADMIN)
    if token is None or find_by_token(session=session, token=token) is None:
        raise Unauthorized(LIVE_CREATE)


CREATE_RULES = {
    "open": ([{}], "anyone, with or without a token.", ()),
    "auto": ([{bearer.scheme_name: []}, {}],
             "no token is needed over a loopback connection (client and server on this machine); "
             "from elsewhere, the admin token or a participant's.", (LIVE_CREATE,)),
    "token": ([{bearer.scheme_name: []}], "the admin token or a participant's.", (LIVE_CREATE,)),
    "admin": ([{bearer.scheme_name: []}], "the admin token.", (LIVE_CREATE_ADMIN,)),
}
"""COACHLAB_LIVE_CREATE -> who may create a live session, as the OpenAPI document says it (check_may_create
decides): the security alternatives ({} is none), the sentence, the 401's details."""


def document_create_rule(spec: dict, rule: str) -> dict:
    """The OpenAPI document with POST /api/live-sessions saying this server's rule (`CREATE_RULES`). Idempotent."""
    security, sentence, refusals = CREATE_RULES[rule]
    operation = spec["paths"]["/api/live-sessions"]["post"]
    operation["security"] = security
    operation["description"] = (f"{create_live_session.__doc__}\n\n"
                                f"Who may create one (COACHLAB_LIVE_CREATE={rule}): {sentence}")
    operation["responses"].pop("401", None)
    if refusals:
        operation["responses"]["401"] = documented(*((401, detail) for detail in refusals))[401]
    return spec


@router.post("/api/live-sessions", response_model=LiveCreated, status_code=status.HTTP_201_CREATED,
             responses=documented((401, LIVE_CREATE), (401, LIVE_CREATE_ADMIN)))  # this server's: document_create_rule
async def create_live_session(body: LiveCreate, request: Request, db: DatabaseDep, token: TokenDep) -> LiveCreated:
    """Start a live training session; its token reads it and drives it."""

    def work(session: Session) -> LiveCreated:
        check_may_create(request, session, token)
        row, secret = store.new_session(session=session, algorithm=body.algorithm, seed=body.seed, label=body.label,
                                         reading=body.reading)
        return LiveCreated(session_id=row.id, token=secret)

    return await db.run(work)


@router.get("/api/live-sessions/{session_id}", response_model=LiveStatus,
            responses=documented((401, BAD_TOKEN), (404, UNKNOWN_LIVE)))
async def get_live_session(session_id: str, request: Request, db: DatabaseDep, token: TokenDep) -> LiveStatus:
    """Step, clock, pause and mode, and the feedback acknowledged so far."""
    row = await db.run(store.find, kind="read", session_id=session_id)
    if row is None:
        raise NotFound(UNKNOWN_LIVE)
    if not (store.token_matches(row, token) or is_admin(request, token)):
        raise Unauthorized(BAD_TOKEN)
    return LiveStatus(**(request.app.state.live.status(session_id) or store.status(row)))


@router.websocket("/ws/live/{session_id}")
async def live_socket(websocket: WebSocket, session_id: str, token: str | None = None) -> None:
    """Frames out, feedback and scene changes in (docs/live.md)."""
    await websocket.app.state.live.serve(websocket, session_id, token)
