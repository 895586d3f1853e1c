"""The FastAPI app: `create_app(settings)` wires database, protocol, routes and error bodies.

Every error is JSON `{"detail": ...}`: a database that cannot take the request now (a lock
or connection that did not come in time, a server that went away) is 503 with
Retry-After, anything unforeseen a JSON 500 (and a traceback in the log).
"""

from __future__ import annotations

import logging
import random
from contextlib import asynccontextmanager
from pathlib import Path

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, RedirectResponse
from fastapi.staticfiles import StaticFiles
from sqlalchemy.exc import OperationalError
from sqlalchemy.exc import TimeoutError as PoolTimeout
from starlette.exceptions import HTTPException

from server.console import report_routes as reports
from server.console import routes as console
from server.console.monitor import Medians
from server.console.timeline import Timelines
from server.core import health
from server.core.admin_token import resolve_admin_token
from server.core.config import Settings, get_settings
from server.core.db import make_engine, make_session_factory
from server.core.docs_page import add_docs
from server.core.errors import (
    BAD_BODY,
    DB_UNAVAILABLE,
    INTERNAL,
    OVERLOADED,
    TOO_LARGE,
    StudyError,
    Unavailable,
    described_errors,
    documented,
)
from server.core.migrate import upgrade
from server.core.transactions import LANE_CONNECTIONS, Database
from server.core.web import AllowMethods, BodyLimit, SecurityHeaders
from server.dog import admin_routes as admin
from server.dog import participant_routes as participants
from server.dog import routes as dog
from server.dog.export import save_study_facts
from server.live import admin_routes as live_admin
from server.live import routes as live
from server.live.runner import LiveRunner
from server.live.watch import bus_for
from server.participants import form_routes as forms
from server.robot_study import admin_routes as robot_admin
from server.robot_study import routes as robot
from server.robot_study.jobs import RobotJobs
from server.robot_study.service import socket_token_refusal
from server.studies import admin_routes as studies_admin
from server.studies import routes as studies_pages
from server.studies.service import (
    StudyProtocols,
    ensure_default_studies,
    prepare_batch,
    protocol_file_data,
)
from study.dog.protocol import load_protocol
from study.robot_study.protocol import RobotProtocol

STATIC = Path(__file__).resolve().parents[2] / "static"
BACKGROUND_CONNECTIONS = 4
"""Pooled connections beyond the requests' slots, for live sessions and robot-study jobs."""
log = logging.getLogger("coachlab")


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or get_settings()
    protocol = load_protocol(settings.protocol_file)
    robot_protocol = load_protocol(settings.robot_protocol_file, RobotProtocol)

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        engine = make_engine(settings.database_url, pool_size=settings.db_slots + LANE_CONNECTIONS + BACKGROUND_CONNECTIONS)
        upgrade(engine)
        app.state.database = Database(engine, slots=settings.db_slots, wait_s=settings.db_wait_s,
                                      prepare=prepare_batch)
        app.state.session_factory = make_session_factory(engine)
        save_study_facts(app.state.session_factory, protocol.facts())
        with app.state.session_factory() as session, session.begin():
            ensure_default_studies(session=session, protocols={
                "dog": protocol_file_data(settings.protocol_file), "robot": protocol_file_data(settings.robot_protocol_file)})
        app.state.watch = bus_for(settings.database_url)
        await app.state.watch.start()
        app.state.live = LiveRunner(app.state.session_factory, settings.live_max_sessions, app.state.watch,
                                    token_refusal=socket_token_refusal, on_released=app.state.timelines.released)
        await app.state.live.start()
        app.state.robot_jobs = RobotJobs(app.state.session_factory, settings.database_url, app.state.studies,
                                         settings.robot_workers)
        await app.state.robot_jobs.start()
        app.state.timelines.start(app.state.session_factory)
        yield
        app.state.timelines.stop()
        await app.state.robot_jobs.stop()
        await app.state.live.stop()
        await app.state.watch.stop()
        engine.dispose()

    app = FastAPI(title="CoachLab", version="0.1.0", lifespan=lifespan, docs_url=None, redoc_url=None,
                  telemetry=None if settings.telemetry else {"tracing": False, "metrics": False, "logs": False},
                  responses=documented((400, BAD_BODY), (413, TOO_LARGE), (503, OVERLOADED), (503, DB_UNAVAILABLE)),
                  description="Crowd studies of human feedback after COACH (MacGlashan et al., ICML 2017).")
    fastapi_openapi = app.openapi

    def openapi() -> dict:
        """FastAPI's document (cached), edited in place to say what this server takes: its protocols' forms,
        its rule for live sessions, and every refusal as a Problem."""
        spec = described_errors(fastapi_openapi())
        forms.document_forms(spec, protocol)
        robot.document_questionnaire(spec, robot_protocol)
        return live.document_create_rule(spec, settings.live_create)

    app.openapi = openapi
    app.state.settings = settings
    app.state.protocol = protocol
    app.state.robot_protocol = robot_protocol
    app.state.trials = {c: protocol.trials(c) for c in protocol.conditions}
    app.state.admin_token, _ = resolve_admin_token(settings)
    app.state.rng = random.Random()
    app.state.studies = StudyProtocols()
    app.state.medians = Medians()
    app.state.timelines = Timelines(settings.database_url, prepare=settings.prepare_replays)

    @app.exception_handler(RequestValidationError)
    async def _invalid(_request: Request, exc: RequestValidationError) -> JSONResponse:
        # loc/msg/type only: the echoed input may be NaN or huge, and is the client's anyway
        errors = [{"loc": list(e["loc"]), "msg": e["msg"], "type": e["type"]} for e in exc.errors()]
        return JSONResponse({"detail": errors}, status_code=422)

    @app.exception_handler(StudyError)
    async def _study_error(_request: Request, exc: StudyError) -> JSONResponse:
        return JSONResponse({"detail": exc.detail}, status_code=exc.status_code, headers=exc.headers)

    @app.exception_handler(HTTPException)
    async def _http_error(_request: Request, exc: HTTPException) -> JSONResponse:
        detail = {413: TOO_LARGE, 400: BAD_BODY}.get(exc.status_code, exc.detail)
        headers = {**(exc.headers or {}), **({"Connection": "close"} if exc.status_code == 413 else {})}
        return JSONResponse({"detail": detail}, status_code=exc.status_code, headers=headers)

    @app.exception_handler(OperationalError)
    @app.exception_handler(PoolTimeout)
    async def _database_unavailable(request: Request, exc: Exception) -> JSONResponse:
        log.warning("%s %s: database unavailable: %s", request.method, request.url.path,
                    str(exc).splitlines()[0] if str(exc) else type(exc).__name__)
        return await _study_error(request, Unavailable(DB_UNAVAILABLE))

    @app.exception_handler(Exception)
    async def _internal(_request: Request, _exc: Exception) -> JSONResponse:
        return JSONResponse({"detail": INTERNAL}, status_code=500)

    for module in (dog, participants, forms, admin, health, live, live_admin, robot, robot_admin, studies_admin, studies_pages,
                   console, reports):
        app.include_router(module.router)

    @app.get("/", include_in_schema=False)
    async def index(request: Request) -> RedirectResponse:
        query = f"?{request.url.query}" if request.url.query else ""
        return RedirectResponse(f"/study/{query}")

    add_docs(app)  # Swagger UI from the installed package, not a CDN (server/core/docs_page.py)
    app.add_middleware(AllowMethods)
    app.add_middleware(BodyLimit)
    app.add_middleware(SecurityHeaders)  # outermost: a 413 gets the headers too
    # The dog study's page lives in static/dog/; /study/ is its public URL (links already posted on platforms).
    app.mount("/study", StaticFiles(directory=STATIC / "dog", html=True), name="dog")
    app.mount("/robot-study", StaticFiles(directory=STATIC / "robot_study", html=True), name="robot_study")
    # The rest of static/ answers what no route or mount takes, as the router's default: a mount at "/"
    # would match every path fully, ahead of a route that matches it with another method (an OPTIONS
    # for an API route got the files' 405, a HEAD their 404), and ahead of the router's slash redirects.
    pages, not_found = StaticFiles(directory=STATIC, html=True), app.router.not_found

    async def pages_last(scope, receive, send) -> None:
        await (pages if scope["type"] == "http" else not_found)(scope, receive, send)

    app.router.default = pages_last
    return app


def app_from_env() -> FastAPI:
    """Factory for `uvicorn --factory server.core.app:app_from_env` (multi-worker serving)."""
    return create_app(get_settings())
