"""A study's participant side by its slug: what its page renders, eligibility and registration (either kind).

A participant's own routes stay where they are for the study's kind (/api/participants/{id}/...,
/api/robot-study/participants/{id}/...): the token says which study they belong to."""

from __future__ import annotations

from pathlib import Path

from fastapi import APIRouter, Request, Response, status
from fastapi.responses import HTMLResponse, RedirectResponse
from sqlalchemy.orm import Session

from server.core.deps import DatabaseDep, RngDep, SettingsDep, StudiesDep, TokenDep
from server.core.errors import ALREADY_PARTICIPATED, OPTIONAL_BEARER, UNKNOWN_STUDY, Conflict, documented
from server.core.web import PAGE_POLICY
from server.dog import participant_routes as dog
from server.dog import routes as dog_page
from server.participants import service as participants
from server.participants.schemas import Eligibility, Registered
from server.robot_study import routes as robot
from server.robot_study.schemas import RobotRegistered, RobotRegistration
from server.studies import service
from server.studies.schemas import DogStudyPage, RobotStudyPage
from server.studies.service import StudyProtocols

router = APIRouter(tags=["studies"])
NO_BUDGETS = "budget_seconds and practice_seconds are for a robot study's synthetic participants"


def _page(*, session: Session, slug: str, studies: StudyProtocols) -> bytes:
    """The study's page JSON: its row read (the status may have changed), the JSON built once per status and title
    of the protocol it serves (every participant of a study asks for the same page)."""
    study = service.get_study(session=session, slug=slug)
    served = studies.served(study)
    page = served.pages.get((study.status, study.title))
    if page is None:
        head = {"slug": study.slug, "kind": study.kind, "title": study.title, "status": study.status,
                "notice": participants.NEW_REFUSED.get(study.status)}
        model = (DogStudyPage(**head, **dict(dog_page.study_out(served.protocol))) if study.kind == "dog"
                 else RobotStudyPage(**head, **robot.study_out(served.protocol)))
        page = served.pages[study.status, study.title] = model.model_dump_json().encode()
    return page


def _kind(*, session: Session, slug: str, studies: StudyProtocols) -> str:
    study = service.get_study(session=session, slug=slug)
    studies.saw(study)
    return study.kind


async def _kind_of(db, studies: StudyProtocols, slug: str) -> str:
    """The study's kind (404 for an unknown slug), read once per app: a study never changes kind."""
    return studies.kind_of(slug) or await db.run(_kind, kind="read", slug=slug, studies=studies)


@router.get("/api/studies/{slug}", response_model=DogStudyPage | RobotStudyPage,
            responses=documented((404, UNKNOWN_STUDY)))
async def get_study(slug: str, db: DatabaseDep, studies: StudiesDep) -> DogStudyPage | RobotStudyPage:
    """What the study's page renders (as GET /api/study or /api/robot-study for its kind), with its kind and status
    and, unless it is open, why it takes no new participants.

    The row is read again after PAGE_FRESH_S (service.StudyProtocols.page): every participant of a study asks
    for this page, and registration checks the status itself. Answered as the page's own JSON, kept per study
    state (`_page`): FastAPI would validate the returned page
    again against both members of the union before serializing it, which cost more than the page's read."""
    page = await studies.page(slug, lambda: db.run(_page, kind="read", slug=slug, studies=studies))
    return Response(page, media_type="application/json")


def _eligibility(*, session: Session, slug: str, body, token: str | None) -> str:
    study = service.get_study(session=session, slug=slug)
    return participants.eligibility(session=session, body=body, token=token, study=slug,
                                    excluded=study.exclude_studies, status=study.status)


@router.post("/api/studies/{slug}/eligibility", response_model=Eligibility, openapi_extra=OPTIONAL_BEARER,
             responses=documented((404, UNKNOWN_STUDY), (409, ALREADY_PARTICIPATED),
                                  *((409, d) for d in participants.NEW_REFUSED.values())))
async def check_eligibility(slug: str, body: RobotRegistration, db: DatabaseDep, token: TokenDep) -> Eligibility:
    """Before consent: may these platform ids (and this stored token) take part in this study, or resume?"""
    return Eligibility(status=await db.run(_eligibility, kind="read", slug=slug, body=body.registration(),
                                           token=token))


@router.post("/api/studies/{slug}/participants", response_model=Registered | RobotRegistered,
             status_code=status.HTTP_201_CREATED, openapi_extra=OPTIONAL_BEARER,
             responses={**robot.REGISTER_RESPONSES, **documented((404, UNKNOWN_STUDY), (409, NO_BUDGETS))})
async def register(slug: str, body: RobotRegistration, db: DatabaseDep, studies: StudiesDep, token: TokenDep,
                   settings: SettingsDep, rng: RngDep, response: Response) -> Registered | RobotRegistered:
    """Start a participant in this study (the body and answers of its kind's registration), or resume one (200).

    Answered as its kind's own JSON, as GET /api/studies/{slug} is (no second validation against the union)."""
    if await _kind_of(db, studies, slug) == "robot":
        registered = await robot.registered(db, slug, body, token, studies, settings, rng, response)
    elif body.budget_seconds is not None or body.practice_seconds is not None:
        raise Conflict(NO_BUDGETS)  # the body is well-formed: it is this study's kind that takes none
    else:
        registered = await dog.registered(db, slug, body.registration(), token, studies, settings, rng, response)
    return Response(registered.model_dump_json(), status_code=response.status_code or status.HTTP_201_CREATED,
                    media_type="application/json")


PAGES = Path(__file__).resolve().parents[2] / "static"
KIND_PAGES = {"dog": ("dog", "/study/"), "robot": ("robot_study", "/robot-study/")}
"""A kind -> its page's folder in static/ and the URL its files are served under (the default study's)."""
BASE_POLICY = PAGE_POLICY.replace("base-uri 'none'", "base-uri 'self'")
"""A study's page names its files relative to its kind's folder (<base>), so it may set a base of this origin."""


@router.get("/s/{slug}", include_in_schema=False)
async def study_page_slash(slug: str, request: Request) -> RedirectResponse:
    query = f"?{request.url.query}" if request.url.query else ""
    return RedirectResponse(f"/s/{slug}/{query}")


@router.get("/s/{slug}/", include_in_schema=False, response_class=HTMLResponse)
async def study_page(slug: str, db: DatabaseDep, studies: StudiesDep) -> HTMLResponse:
    """The study's participants' page: its kind's page, reading this study's API (static/dog/api.js, studySlug)."""
    folder, base = KIND_PAGES[await _kind_of(db, studies, slug)]
    html = (PAGES / folder / "index.html").read_text(encoding="utf-8")
    return HTMLResponse(html.replace("<head>", f'<head>\n  <base href="{base}">', 1),
                        headers={"Content-Security-Policy": BASE_POLICY, "Cache-Control": "no-store"})
