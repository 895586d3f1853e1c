"""The researcher's side: progress per condition and the CSV exports."""

from fastapi import APIRouter, Depends
from fastapi.responses import JSONResponse

from server.core.deps import DatabaseDep, ProtocolDep, SettingsDep, require_admin
from server.core.errors import ADMIN_ONLY, NO_FACTS, NotFound, documented
from server.core.export import CSVResponse, csv_export
from server.dog import export
from server.participants import service as participants
from server.participants.schemas import Summary

router = APIRouter(prefix="/api/admin", tags=["admin"], dependencies=[Depends(require_admin)],
                   responses=documented((401, ADMIN_ONLY)))


@router.get("/summary", response_model=Summary)
async def get_summary(db: DatabaseDep, protocol: ProtocolDep, settings: SettingsDep) -> Summary:
    """Started, completed, active and abandoned participants per condition."""
    return Summary(**await db.run(participants.summary, kind="read", conditions=protocol.conditions,
                                  active_minutes=settings.active_minutes))


@router.get("/export/responses.csv", response_class=CSVResponse)
async def export_responses(db: DatabaseDep) -> CSVResponse:
    """Every response, one row each (long format)."""
    return await csv_export(db, export.response_rows_from, export.RESPONSE_COLUMNS, "responses.csv")


@router.get("/export/participants.csv", response_class=CSVResponse)
async def export_participants(db: DatabaseDep) -> CSVResponse:
    """Every participant, worker ids replaced by a salted hash."""
    return await csv_export(db, export.participant_rows_from, export.PARTICIPANT_COLUMNS, "participants.csv")


@router.get("/export/questionnaire.csv", response_class=CSVResponse)
async def export_questionnaire(db: DatabaseDep) -> CSVResponse:
    """Every questionnaire answer, one row each."""
    return await csv_export(db, export.questionnaire_rows_from, export.FORM_COLUMNS, "questionnaire.csv")


@router.get("/export/comprehension.csv", response_class=CSVResponse)
async def export_comprehension(db: DatabaseDep) -> CSVResponse:
    """Every answer to the comprehension check, one row per question and attempt."""
    return await csv_export(db, export.comprehension_rows_from, export.FORM_COLUMNS, "comprehension.csv")


@router.get("/export/study.json", responses=documented((404, NO_FACTS)))
async def export_study(db: DatabaseDep) -> JSONResponse:
    """The study's facts an analysis needs: conditions, the measured trial, the slider range, the planned tests."""
    facts = await db.run(export.study_facts_from, kind="read")
    if facts is None:
        raise NotFound(NO_FACTS)
    return JSONResponse(facts, headers={"Content-Disposition": 'attachment; filename="study.json"'})
