"""The researcher's studies over HTTP (the admin token): create, list, read, change status, export."""

from __future__ import annotations

from fastapi import APIRouter, Depends, Response, status
from fastapi.responses import JSONResponse
from sqlalchemy.orm import Session

from server.core.deps import DatabaseDep, SettingsDep, require_admin
from server.core.errors import (
    ADMIN_ONLY,
    BAD_SLUG,
    BAD_TRANSITION,
    DUPLICATE_SLUG,
    NO_FACTS,
    PROTOCOL_FIXED,
    UNKNOWN_EXCLUSION,
    UNKNOWN_STUDY,
    NotFound,
    documented,
)
from server.core.export import csv_response, to_csv
from server.studies import service
from server.studies.export import EXPORTS
from server.studies.schemas import StudyChange, StudyCreate, StudyDetail, StudyOut

router = APIRouter(prefix="/api/admin/studies", tags=["studies"], dependencies=[Depends(require_admin)],
                   responses=documented((401, ADMIN_ONLY)))

UNKNOWN_FILE = "this study's kind has no export file of this name"


def _create(*, session: Session, body: StudyCreate, active_minutes: float) -> dict:
    study = service.create_study(session=session, slug=body.slug, kind=body.kind, title=body.title,
                                 protocol=body.protocol, exclude_studies=body.exclude_studies)
    return service.describe(study, {}, detail=True)


def _change(*, session: Session, slug: str, body: StudyChange, active_minutes: float) -> dict:
    study = service.change_study(session=session, slug=slug, status=body.status, title=body.title,
                                 exclude_studies=body.exclude_studies, protocol=body.protocol)
    return service.describe(study, service.counts(session=session, active_minutes=active_minutes, slug=slug),
                            detail=True)


@router.post("", response_model=StudyDetail, status_code=status.HTTP_201_CREATED,
             responses=documented((409, DUPLICATE_SLUG), (422, BAD_SLUG), (409, UNKNOWN_EXCLUSION),
                                  (409, "protocol.layout.start: ... (the JSON path at fault and the problem)")))
async def create_study(body: StudyCreate, db: DatabaseDep, settings: SettingsDep) -> StudyDetail:
    """A new study, a draft: its protocol is checked as a protocol file is (nothing is stored if it fails)."""
    return StudyDetail(**await db.run(_create, body=body, active_minutes=settings.active_minutes))


@router.get("", response_model=list[StudyOut])
async def list_studies(db: DatabaseDep, settings: SettingsDep) -> list[StudyOut]:
    """Every study with its status and its participants per cohort and condition."""
    return [StudyOut(**s) for s in await db.run(service.described, kind="read", active_minutes=settings.active_minutes)]


@router.get("/{slug}", response_model=StudyDetail, responses=documented((404, UNKNOWN_STUDY)))
async def get_study(slug: str, db: DatabaseDep, settings: SettingsDep) -> StudyDetail:
    """One study: its status, times, exclusions, counts, protocol and facts."""
    return StudyDetail(**await db.run(service.described, kind="read", active_minutes=settings.active_minutes,
                                      slug=slug))


@router.patch("/{slug}", response_model=StudyDetail,
              responses=documented((404, UNKNOWN_STUDY), (409, BAD_TRANSITION), (409, PROTOCOL_FIXED),
                                   (409, UNKNOWN_EXCLUSION)))
async def change_study(slug: str, body: StudyChange, db: DatabaseDep, settings: SettingsDep) -> StudyDetail:
    """Open, pause or close a study, or change its title or exclusions (a refused change changes nothing)."""
    return StudyDetail(**await db.run(_change, slug=slug, body=body, active_minutes=settings.active_minutes))


def _export(*, session: Session, slug: str, file: str) -> str | dict | None:
    study = service.get_study(session=session, slug=slug)
    if file == "study.json":
        return study.facts
    if file not in EXPORTS[study.kind]:
        raise NotFound(UNKNOWN_FILE)
    rows_from, columns = EXPORTS[study.kind][file]
    return to_csv(rows_from(session, slug), columns)


@router.get("/{slug}/export/{file}", response_class=Response,
            responses={200: {"content": {"text/csv": {}, "application/json": {}},
                             "description": "The file: a CSV, or study.json"},
                       **documented((404, UNKNOWN_STUDY), (404, UNKNOWN_FILE), (404, NO_FACTS))})
async def export_file(slug: str, file: str, db: DatabaseDep) -> Response:
    """One of the study's export files, as `coachlab export --study SLUG` writes it (each row's `study` is SLUG)."""
    body = await db.run(_export, kind="read", slug=slug, file=file)
    if file == "study.json":
        if body is None:
            raise NotFound(NO_FACTS)
        return JSONResponse(body, headers={"Content-Disposition": 'attachment; filename="study.json"'})
    return csv_response(body, file)
