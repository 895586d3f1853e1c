"""The console's API: who the token is, a study's audit log, monitor, event stream and ZIP, a live
session's timeline and watching it (docs/console.md). The pages are static/console/."""

from __future__ import annotations

from fastapi import APIRouter
from sqlalchemy.orm import Session

from server.console import audit
from server.console.schemas import AuditRow, WhoAmI
from server.console.tokens import NOT_YOUR_STUDY, Researcher
from server.core.deps import DatabaseDep, ResearcherDep, StudyResearcherDep
from server.core.errors import RESEARCHER_ONLY, UNKNOWN_STUDY, documented
from server.studies import service

router = APIRouter(tags=["console"], responses=documented((401, RESEARCHER_ONLY)))
STUDY_REFUSALS = documented((403, NOT_YOUR_STUDY), (404, UNKNOWN_STUDY))


def _whoami(*, session: Session, researcher: Researcher) -> WhoAmI:
    slugs = sorted(s.slug for s in service.list_studies(session=session))
    return WhoAmI(role=researcher.role, studies=[s for s in slugs if researcher.may_see(s)])


@router.get("/api/admin/whoami", response_model=WhoAmI)
async def whoami(db: DatabaseDep, researcher: ResearcherDep) -> WhoAmI:
    """Who this token is: the admin (every study) or a collaborator (the studies it was made for), slugs sorted."""
    return await db.run(_whoami, kind="read", researcher=researcher)


def _audit(*, session: Session, slug: str) -> list[dict]:
    service.get_study(session=session, slug=slug)
    return audit.entries(session=session, study=slug)


@router.get("/api/admin/studies/{slug}/audit", response_model=list[AuditRow], responses=STUDY_REFUSALS)
async def study_audit(slug: str, db: DatabaseDep, researcher: StudyResearcherDep) -> list[AuditRow]:
    """Every action that changed the study or took its data out: who, what, when (oldest first)."""
    return [AuditRow(**e) for e in await db.run(_audit, kind="read", slug=slug)]
