"""The researcher's side: progress per condition and the CSV exports."""

from fastapi import APIRouter, Depends
from fastapi.responses import JSONResponse, PlainTextResponse

from server import export, participants
from server.deps import ProtocolDep, ReadSessionDep, SettingsDep, require_admin
from server.errors import ADMIN_ONLY, NO_FACTS, NotFound, documented
from server.schemas import Summary

router = APIRouter(prefix="/api/admin", tags=["admin"], dependencies=[Depends(require_admin)],
                   responses=documented((401, ADMIN_ONLY)))


class CSVResponse(PlainTextResponse):
    media_type = "text/csv"


def _csv(body: str, filename: str) -> CSVResponse:
    return CSVResponse(body, headers={"Content-Disposition": f'attachment; filename="{filename}"'})


@router.get("/summary", response_model=Summary)
def get_summary(session: ReadSessionDep, protocol: ProtocolDep, settings: SettingsDep) -> Summary:
    """Started, completed, active and abandoned participants per condition."""
    return Summary(**participants.summary(session=session, conditions=protocol.conditions, active_minutes=settings.active_minutes))


@router.get("/export/responses.csv", response_class=CSVResponse)
def export_responses(session: ReadSessionDep) -> CSVResponse:
    """Every response, one row each (long format)."""
    return _csv(export.to_csv(export.response_rows_from(session), export.RESPONSE_COLUMNS), "responses.csv")


@router.get("/export/participants.csv", response_class=CSVResponse)
def export_participants(session: ReadSessionDep) -> CSVResponse:
    """Every participant, worker ids replaced by a salted hash."""
    return _csv(export.to_csv(export.participant_rows_from(session), export.PARTICIPANT_COLUMNS), "participants.csv")


@router.get("/export/questionnaire.csv", response_class=CSVResponse)
def export_questionnaire(session: ReadSessionDep) -> CSVResponse:
    """Every questionnaire answer, one row each."""
    return _csv(export.to_csv(export.questionnaire_rows_from(session), export.FORM_COLUMNS), "questionnaire.csv")


@router.get("/export/comprehension.csv", response_class=CSVResponse)
def export_comprehension(session: ReadSessionDep) -> CSVResponse:
    """Every answer to the comprehension check, one row per question and attempt."""
    return _csv(export.to_csv(export.comprehension_rows_from(session), export.FORM_COLUMNS), "comprehension.csv")


@router.get("/export/study.json", responses=documented((404, NO_FACTS)))
def export_study(session: ReadSessionDep) -> JSONResponse:
    """The study's facts an analysis needs: conditions, the measured trial, the slider range, the planned tests."""
    facts = export.study_facts_from(session)
    if facts is None:
        raise NotFound(NO_FACTS)
    return JSONResponse(facts, headers={"Content-Disposition": 'attachment; filename="study.json"'})
