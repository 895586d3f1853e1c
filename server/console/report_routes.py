"""A study's report over HTTP, for the console's Data page: what `coachlab report dog|robot --database-url URL
--study SLUG --format html` prints, with its cohort filter and `--models`."""

from __future__ import annotations

from typing import Literal

from fastapi import APIRouter
from fastapi.responses import HTMLResponse
from starlette.concurrency import run_in_threadpool

from server.console.audit import exported
from server.console.tokens import NOT_YOUR_STUDY
from server.core.deps import DatabaseDep, SettingsDep, StudyResearcherDep
from server.core.errors import RESEARCHER_ONLY, UNKNOWN_STUDY, Conflict, documented
from server.reports.dog import DogReport, write_dog_report
from server.reports.robot_study import RobotStudyReport, write_robot_study_report
from server.reports.sources import ReportError
from server.studies import service

router = APIRouter(prefix="/api/admin/studies", tags=["console"],
                   responses=documented((401, RESEARCHER_ONLY), (403, NOT_YOUR_STUDY), (404, UNKNOWN_STUDY)))
NO_REPORT = "no report yet: (the report's one-line reason, as `coachlab report` prints it)"


def report_html(*, kind: str, database_url: str, slug: str, cohort: str, models: bool) -> str:
    """The study's report as HTML, computed as `coachlab report` computes it (ReportError: why not)."""
    who = None if cohort == "all" else cohort
    if kind == "dog":
        asked = DogReport(database_url=database_url, study=slug, cohort=who, models=models, fmt="html")
        return write_dog_report(asked).text
    asked = RobotStudyReport(database_url=database_url, study=slug, cohort=who, models=models, fmt="html")
    return write_robot_study_report(asked).text


def _kind(*, session, slug: str) -> str:
    return service.get_study(session=session, slug=slug).kind


@router.get("/{slug}/report.html", response_class=HTMLResponse, responses=documented((409, NO_REPORT)))
async def study_report(slug: str, db: DatabaseDep, settings: SettingsDep, researcher: StudyResearcherDep,
                       cohort: Literal["live", "pilot", "synthetic", "all"] = "live",
                       models: bool = False) -> HTMLResponse:
    """The study's report (`coachlab report dog|robot --study SLUG --format html`), for its cohort, with the models."""
    kind = await db.run(_kind, kind="read", slug=slug)
    await exported(db, actor=researcher.actor, study=slug, files=["report.html"])
    try:
        html = await run_in_threadpool(report_html, kind=kind, database_url=settings.database_url, slug=slug,
                                       cohort=cohort, models=models)
    except ReportError as exc:
        raise Conflict(str(exc)) from None
    return HTMLResponse(html)
