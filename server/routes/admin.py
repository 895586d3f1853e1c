"""The researcher's side: progress per condition and the CSV exports."""

from fastapi import APIRouter, Depends
from fastapi.responses import PlainTextResponse

from server import export, participants
from server.deps import ProtocolDep, ReadSessionDep, SettingsDep, require_admin
from server.errors import ADMIN_ONLY, documented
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
    return Summary(**participants.summary(session=session, protocol=protocol, active_minutes=settings.active_minutes))


@router.get("/export/responses.csv", response_class=CSVResponse)
def export_responses(session: ReadSessionDep) -> CSVResponse:
    """Every response, one row each (long format)."""
    return _csv(export.to_csv(export.response_rows_from(session), export.RESPONSE_COLUMNS), "responses.csv")


@router.get("/export/participants.csv", response_class=CSVResponse)
def export_participants(session: ReadSessionDep) -> CSVResponse:
    """Every participant, worker ids replaced by a salted hash."""
    return _csv(export.to_csv(export.participant_rows_from(session), export.PARTICIPANT_COLUMNS), "participants.csv")
