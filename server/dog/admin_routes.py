"""The researcher's side: progress per condition and the CSV exports."""

from typing import Annotated

from fastapi import APIRouter, Depends
from fastapi.responses import JSONResponse

from server.console.audit import exported
from server.console.tokens import NOT_YOUR_STUDY, Researcher
from server.core.deps import DatabaseDep, ProtocolDep, SettingsDep, researcher_for
from server.core.errors import NO_FACTS, RESEARCHER_ONLY, NotFound, documented
from server.core.export import CSVResponse, csv_export
from server.dog import export
from server.participants import service as participants
from server.participants.schemas import Summary

router = APIRouter(prefix="/api/admin", tags=["admin"],
                   responses=documented((401, RESEARCHER_ONLY), (403, NOT_YOUR_STUDY)))
DogResearcher = Annotated[Researcher, Depends(researcher_for("dog"))]
"""The admin, or a collaborator of the default dog study (these are its routes)."""


@router.get("/summary", response_model=Summary)
async def get_summary(db: DatabaseDep, protocol: ProtocolDep, settings: SettingsDep, _: DogResearcher) -> Summary:
    """Started, completed, active and abandoned participants per condition."""
    return Summary(**await db.run(participants.summary, kind="read", conditions=protocol.conditions,
                                  active_minutes=settings.active_minutes))


@router.get("/export/responses.csv", response_class=CSVResponse)
async def export_responses(db: DatabaseDep, researcher: DogResearcher) -> CSVResponse:
    """Every response, one row each (long format)."""
    await exported(db, actor=researcher.actor, study="dog", files=["responses.csv"])
    return await csv_export(db, export.response_rows_from, export.RESPONSE_COLUMNS, "responses.csv")


@router.get("/export/participants.csv", response_class=CSVResponse)
async def export_participants(db: DatabaseDep, researcher: DogResearcher) -> CSVResponse:
    """Every participant, worker ids replaced by a salted hash."""
    await exported(db, actor=researcher.actor, study="dog", files=["participants.csv"])
    return await csv_export(db, export.participant_rows_from, export.PARTICIPANT_COLUMNS, "participants.csv")


@router.get("/export/questionnaire.csv", response_class=CSVResponse)
async def export_questionnaire(db: DatabaseDep, researcher: DogResearcher) -> CSVResponse:
    """Every questionnaire answer, one row each."""
    await exported(db, actor=researcher.actor, study="dog", files=["questionnaire.csv"])
    return await csv_export(db, export.questionnaire_rows_from, export.FORM_COLUMNS, "questionnaire.csv")


@router.get("/export/comprehension.csv", response_class=CSVResponse)
async def export_comprehension(db: DatabaseDep, researcher: DogResearcher) -> CSVResponse:
    """Every answer to the comprehension check, one row per question and attempt."""
    await exported(db, actor=researcher.actor, study="dog", files=["comprehension.csv"])
    return await csv_export(db, export.comprehension_rows_from, export.FORM_COLUMNS, "comprehension.csv")


@router.get("/export/study.json", responses=documented((404, NO_FACTS)))
async def export_study(db: DatabaseDep, researcher: DogResearcher) -> JSONResponse:
    """The study's facts an analysis needs: conditions, the measured trial, the slider range, the planned tests."""
    await exported(db, actor=researcher.actor, study="dog", files=["study.json"])
    facts = await db.run(export.study_facts_from, kind="read")
    if facts is None:
        raise NotFound(NO_FACTS)
    return JSONResponse(facts, headers={"Content-Disposition": 'attachment; filename="study.json"'})
