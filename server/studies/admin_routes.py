"""The researcher's studies over HTTP: create, list, read, change status, copy, export.

The admin token sees every study; a collaborator token (server.console.tokens) only its own, and
may not create or copy one. Every change and every export is written to the audit log
(server.console.audit) in the transaction that makes it."""

from __future__ import annotations

from fastapi import APIRouter, Depends, Response, status
from fastapi.responses import JSONResponse
from sqlalchemy.orm import Session

from server.console import audit
from server.console.tokens import ADMIN, ADMIN_ACTION, NOT_YOUR_STUDY, Researcher
from server.core.deps import DatabaseDep, ResearcherDep, SettingsDep, StudiesDep, StudyResearcherDep, require_admin
from server.core.errors import (
    RESEARCHER_ONLY,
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
from server.studies.schemas import StudyChange, StudyCopy, StudyCreate, StudyDetail, StudyOut

router = APIRouter(prefix="/api/admin/studies", tags=["studies"], responses=documented((401, RESEARCHER_ONLY)))

UNKNOWN_FILE = "this study's kind has no export file of this name"


def _create(*, session: Session, body: StudyCreate, active_minutes: float, actor: str) -> dict:
    study = service.create_study(session=session, slug=body.slug, kind=body.kind, title=body.title,
                                 protocol=body.protocol, exclude_studies=body.exclude_studies)
    service.audited(session=session, action="create", study=study, before=None, kwargs={}, actor=actor)
    return service.describe(study, {}, detail=True)


def _change(*, session: Session, slug: str, body: StudyChange, active_minutes: float, actor: str) -> dict:
    before = service.get_study(session=session, slug=slug, lock=True).status
    study = service.change_study(session=session, slug=slug, status=body.status, title=body.title,
                                 exclude_studies=body.exclude_studies, protocol=body.protocol)
    service.audited(session=session, action="change", study=study, before=before,
                    kwargs=body.model_dump(exclude_none=True), actor=actor)
    return service.describe(study, service.counts(session=session, active_minutes=active_minutes, slug=slug),
                            detail=True)


def _copy(*, session: Session, slug: str, body: StudyCopy, active_minutes: float, actor: str) -> dict:
    study = service.copy_study(session=session, slug=slug, new_slug=body.slug, title=body.title)
    service.audited(session=session, action="copy", study=study, before=None, kwargs={"slug": slug}, actor=actor)
    return service.describe(study, {}, detail=True)


def _visible(*, session: Session, active_minutes: float, researcher: Researcher) -> list[dict]:
    return [s for s in service.described(session=session, active_minutes=active_minutes)
            if researcher.may_see(s["slug"])]


@router.post("", response_model=StudyDetail, status_code=status.HTTP_201_CREATED, dependencies=[Depends(require_admin)],
             responses=documented((403, ADMIN_ACTION), (409, DUPLICATE_SLUG), (422, BAD_SLUG), (409, UNKNOWN_EXCLUSION),
                                  (409, "protocol.layout.start: ... (the JSON path at fault and the problem)")))
async def create_study(body: StudyCreate, db: DatabaseDep, settings: SettingsDep) -> StudyDetail:
    """A new study, a draft: its protocol is checked as a protocol file is (nothing is stored if it fails). Admin only."""
    return StudyDetail(**await db.run(_create, body=body, active_minutes=settings.active_minutes,
                                      actor=ADMIN.actor))


@router.get("", response_model=list[StudyOut])
async def list_studies(db: DatabaseDep, settings: SettingsDep, researcher: ResearcherDep) -> list[StudyOut]:
    """Every study the token may see, with its status, its participants per cohort and condition and the median
    time to complete."""
    return [StudyOut(**s) for s in await db.run(_visible, kind="read", active_minutes=settings.active_minutes,
                                                researcher=researcher)]


@router.get("/{slug}", response_model=StudyDetail, responses=documented((403, NOT_YOUR_STUDY), (404, UNKNOWN_STUDY)))
async def get_study(slug: str, db: DatabaseDep, settings: SettingsDep, researcher: StudyResearcherDep) -> StudyDetail:
    """One study: its status, times, exclusions, counts, protocol and facts."""
    return StudyDetail(**await db.run(service.described, kind="read", active_minutes=settings.active_minutes,
                                      slug=slug))


@router.patch("/{slug}", response_model=StudyDetail,
              responses=documented((403, NOT_YOUR_STUDY), (404, UNKNOWN_STUDY), (409, BAD_TRANSITION),
                                   (409, PROTOCOL_FIXED), (409, UNKNOWN_EXCLUSION)))
async def change_study(slug: str, body: StudyChange, db: DatabaseDep, settings: SettingsDep,
                       researcher: StudyResearcherDep, studies: StudiesDep) -> StudyDetail:
    """Open, pause or close a study, or change its title or exclusions (a refused change changes nothing)."""
    changed = await db.run(_change, slug=slug, body=body, active_minutes=settings.active_minutes,
                           actor=researcher.actor)
    studies.changed(slug)  # this app's participants see the new page at once
    return StudyDetail(**changed)


@router.post("/{slug}/copy", response_model=StudyDetail, status_code=status.HTTP_201_CREATED,
             dependencies=[Depends(require_admin)],
             responses=documented((403, ADMIN_ACTION), (404, UNKNOWN_STUDY), (409, DUPLICATE_SLUG), (422, BAD_SLUG)))
async def copy_study(slug: str, body: StudyCopy, db: DatabaseDep, settings: SettingsDep) -> StudyDetail:
    """A new draft with the study's kind, protocol and exclusions (`coachlab study copy`). Admin only."""
    return StudyDetail(**await db.run(_copy, slug=slug, body=body, active_minutes=settings.active_minutes,
                                      actor=ADMIN.actor))


def _audit_export(*, session: Session, slug: str, file: str, actor: str) -> None:
    study = service.get_study(session=session, slug=slug)
    if file != "study.json" and file not in EXPORTS[study.kind]:
        raise NotFound(UNKNOWN_FILE)
    audit.record(session=session, actor=actor, action="export", study=slug, files=[file])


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
                       **documented((403, NOT_YOUR_STUDY), (404, UNKNOWN_STUDY), (404, UNKNOWN_FILE),
                                    (404, NO_FACTS))})
async def export_file(slug: str, file: str, db: DatabaseDep, researcher: StudyResearcherDep) -> Response:
    """One of the study's export files, as `coachlab export --study SLUG` writes it (each row's `study` is SLUG)."""
    await db.run(_audit_export, slug=slug, file=file, actor=researcher.actor)
    body = await db.run(_export, kind="read", slug=slug, file=file)
    if file == "study.json":
        if body is None:
            raise NotFound(NO_FACTS)
        return JSONResponse(body, headers={"Content-Disposition": 'attachment; filename="study.json"'})
    return csv_response(body, file)
