"""The console's API: who the token is, a study's audit log, monitor, event stream and ZIP, a live
session's timeline and watching it (docs/console.md). The pages are static/console/.

The event stream polls a change counter (monitor.fingerprint: one aggregate row, every POLL_S)
on both backends, and sends a fresh monitor when it moved. Not PostgreSQL's LISTEN/NOTIFY: what
moves a monitor is written by every participant route of both kinds, the robot study's jobs and
the live sessions' writer, on any worker; a NOTIFY would have to be added to each of those
write paths (or as triggers, one set per backend), and SQLite has nothing to listen to. The poll
is one indexed aggregate per open console per POLL_S, it sees every worker's writes alike, and it
keeps the 2-second promise with room: a change is seen within POLL_S plus one monitor's time.
"""

from __future__ import annotations

import asyncio
import io
import time
import zipfile

import orjson
from fastapi import APIRouter, Request, Response, WebSocket
from fastapi.responses import StreamingResponse
from sqlalchemy.orm import Session

from server.console import audit, timeline, tokens
from server.console.monitor import fingerprint, monitor
from server.console.schemas import AuditRow, Monitor, Timeline, WhoAmI
from server.console.tokens import NOT_YOUR_STUDY, Researcher
from server.core.deps import (
    DatabaseDep,
    MediansDep,
    ResearcherDep,
    SettingsDep,
    StudiesDep,
    StudyResearcherDep,
    TimelinesDep,
    get_researcher,
)
from server.core.errors import RESEARCHER_ONLY, UNKNOWN_STUDY, Forbidden, Unauthorized, documented
from server.core.export import to_csv
from server.live import messages
from server.live.schemas import UNKNOWN_LIVE
from server.studies import service
from server.studies.export import study_files

router = APIRouter(tags=["console"], responses=documented((401, RESEARCHER_ONLY)))
STUDY_REFUSALS = documented((403, NOT_YOUR_STUDY), (404, UNKNOWN_STUDY))
POLL_S = 0.5
"""How often the event stream reads the study's change counter."""
REFRESH_S = 15.0
"""A monitor at least this often even without progress: who dropped out moves with the clock."""
KEEPALIVE_S = 5.0
"""A comment line at least this often, so proxies and the page see the stream is alive."""


def _whoami(*, session: Session, researcher: Researcher) -> WhoAmI:
    slugs = sorted(s.slug for s in service.list_studies(session=session))
    return WhoAmI(role=researcher.role, studies=[s for s in slugs if researcher.may_see(s)])


@router.get("/api/admin/whoami", response_model=WhoAmI)
async def whoami(db: DatabaseDep, kept: TimelinesDep, researcher: ResearcherDep) -> WhoAmI:
    """Who this token is: the admin (every study) or a collaborator (the studies it was made for), slugs sorted."""
    kept.warm()  # a researcher signed in: the replays' process starts now, before a replay is asked for
    return await db.run(_whoami, kind="read", researcher=researcher)


def _audit(*, session: Session, slug: str) -> list[dict]:
    service.get_study(session=session, slug=slug)
    return audit.entries(session=session, study=slug)


@router.get("/api/admin/studies/{slug}/audit", response_model=list[AuditRow], responses=STUDY_REFUSALS)
async def study_audit(slug: str, db: DatabaseDep, researcher: StudyResearcherDep) -> list[AuditRow]:
    """Every action that changed the study or took its data out: who, what, when (oldest first)."""
    return [AuditRow(**e) for e in await db.run(_audit, kind="read", slug=slug)]


@router.get("/api/admin/studies/{slug}/monitor", response_model=Monitor, responses=STUDY_REFUSALS)
async def study_monitor(slug: str, db: DatabaseDep, settings: SettingsDep, studies: StudiesDep, kept: MediansDep,
                        researcher: StudyResearcherDep) -> Monitor:
    """The study's balance per cohort and condition, median time to complete, who is in it now and where, who
    dropped out, the comprehension failures and the questionnaire answers."""
    return Monitor(**await db.run(monitor, kind="read", slug=slug, studies=studies, kept=kept,
                                  active_minutes=settings.active_minutes))


def _event(body: Monitor) -> str:
    return f"event: monitor\ndata: {body.model_dump_json()}\n\n"


@router.get("/api/admin/studies/{slug}/events", response_class=StreamingResponse, responses={
    200: {"content": {"text/event-stream": {}}, "description": "Server-sent events: `monitor`, each a whole Monitor; "
          "`refused` (`{\"detail\"}`) and the end, when the collaborator token was revoked meanwhile. A request "
          "whose Accept does not name text/event-stream (an SSE client's always does) gets the first event only"},
    **STUDY_REFUSALS})
async def study_events(slug: str, request: Request, db: DatabaseDep, settings: SettingsDep, studies: StudiesDep,
                       kept: MediansDep, researcher: StudyResearcherDep) -> StreamingResponse:
    """The study's monitor as a stream: one at once, then a fresh one within POLL_S of any progress; a collaborator
    token revoked meanwhile ends it within RECHECK_S (a `refused` event). Only for a client that asks for a stream
    (`Accept: text/event-stream`): any other gets the first event and the end."""

    async def read() -> tuple[tuple, Monitor]:
        mark = await db.run(fingerprint, kind="read", slug=slug)
        return mark, Monitor(**await db.run(monitor, kind="read", slug=slug, studies=studies, kept=kept,
                                            active_minutes=settings.active_minutes))

    mark, first = await read()  # an unknown slug is a 404 here, before the stream starts
    streaming = "text/event-stream" in request.headers.get("accept", "")

    async def stream():
        nonlocal mark
        yield _event(first)
        if not streaming:  # a client that did not ask for a stream (an SSE client always does): the one event
            return
        sent = spoke = checked = time.monotonic()
        while not await request.is_disconnected():
            await asyncio.sleep(POLL_S)
            if researcher.token_id is not None and time.monotonic() - checked > tokens.RECHECK_S:
                checked = time.monotonic()
                if await db.run(tokens.revoked, kind="read", researcher=researcher):
                    yield f"event: refused\ndata: {orjson.dumps({'detail': RESEARCHER_ONLY}).decode()}\n\n"
                    return
            now = await db.run(fingerprint, kind="read", slug=slug)
            if now != mark or time.monotonic() - sent > REFRESH_S:
                mark, body = await read()
                yield _event(body)
                sent = spoke = time.monotonic()
            elif time.monotonic() - spoke > KEEPALIVE_S:
                yield ": keepalive\n\n"
                spoke = time.monotonic()

    return StreamingResponse(stream(), media_type="text/event-stream",
                             headers={"Cache-Control": "no-store", "X-Accel-Buffering": "no"})


def _zip_files(*, session: Session, slug: str, actor: str) -> dict[str, str]:
    """The export's audit entry, then the study's files as `coachlab export --study` writes them and audit.csv
    (this export's entry included): one transaction, so no data leaves without its entry."""
    service.get_study(session=session, slug=slug)
    files = {name: body for name, (body, _) in study_files(session, slug).items()}
    audit.record(session=session, actor=actor, action="export", study=slug, files=[*files, "audit.csv"], zip=True)
    files["audit.csv"] = to_csv(audit.csv_rows(session=session, study=slug), audit.COLUMNS)
    return files


@router.get("/api/admin/studies/{slug}/export.zip", response_class=Response, responses={
    200: {"content": {"application/zip": {}}, "description": "The ZIP: the export's files, study.json and audit.csv"},
    **STUDY_REFUSALS})
async def export_zip(slug: str, db: DatabaseDep, researcher: StudyResearcherDep) -> Response:
    """The study's export as one ZIP: the files `coachlab export --study SLUG` writes, study.json and audit.csv."""
    files = await db.run(_zip_files, slug=slug, actor=researcher.actor)
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, body in files.items():
            archive.writestr(name, body.encode("utf-8"))
    return Response(buffer.getvalue(), media_type="application/zip",
                    headers={"Content-Disposition": f'attachment; filename="{slug}-export.zip"', "Cache-Control": "no-store"})


def check_session_study(researcher: Researcher, study: str | None) -> None:
    """A live session is the admin's, or a collaborator's of the study whose participant practised or trained
    in it (403 otherwise: a session of no study is the admin's alone)."""
    if study is None and researcher.role != "admin":
        raise Forbidden(NOT_YOUR_STUDY)
    if study is not None:
        researcher.check(study)


@router.get("/api/admin/live-sessions/{session_id}/timeline", response_model=Timeline, responses=documented(
    (403, NOT_YOUR_STUDY), (404, UNKNOWN_LIVE), (409, timeline.REPLAY_DIFFERS)))
async def live_timeline(session_id: str, db: DatabaseDep, kept: TimelinesDep, researcher: ResearcherDep) -> Response:
    """Every decision and every press of the stored session, re-run from its seed as `coachlab replay` does: each
    press with the decision it was credited to and the policy there just before and after the update."""
    key, study = await db.run(timeline.key_of, kind="read", session_id=session_id)
    check_session_study(researcher, study)
    found = kept.get(key)
    if found is None and (found := await db.run(timeline.stored_body, kind="read", key=key)) is not None:
        kept.keep(key, found)
    if found is None:
        found = await kept.compute(session_id)
    return Response(found, media_type="application/json")


@router.websocket("/ws/watch/{session_id}")
async def watch_socket(websocket: WebSocket, session_id: str, token: str | None = None) -> None:
    """The session's driver's frames and presses, read-only (docs/console.md); closes 4401, 4403, 4404 as the
    live socket's, and 4401 within RECHECK_S of its collaborator token's revocation."""
    app = websocket.app
    await websocket.accept()
    try:
        researcher = await get_researcher(websocket, token)
    except Unauthorized:
        return await websocket.close(*messages.BAD_TOKEN)
    try:
        exists, study = await app.state.database.run(timeline.study_of_session, kind="read", session_id=session_id)
    except Exception:
        return await websocket.close(*messages.DATABASE_UNAVAILABLE)
    if not exists:
        return await websocket.close(*messages.UNKNOWN_SESSION)
    try:
        check_session_study(researcher, study)
    except Forbidden:
        return await websocket.close(*messages.NOT_YOUR_STUDY)

    async def refusal() -> messages.Close | None:  # a collaborator's token revoked meanwhile: closed 4401
        revoked = await app.state.database.run(tokens.revoked, kind="read", researcher=researcher)
        return messages.BAD_TOKEN if revoked else None

    await app.state.watch.serve(websocket, session_id, refusal if researcher.token_id is not None else None,
                                tokens.RECHECK_S)
