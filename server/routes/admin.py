"""The researcher's side: progress per condition and the CSV exports."""

from fastapi import APIRouter, Depends
from fastapi.responses import PlainTextResponse

from server import export, participants
from server.deps import DatabaseDep, ProtocolDep, SettingsDep, require_admin
from server.errors import ADMIN_ONLY, documented
from server.schemas import Summary

router = APIRouter(prefix="/api/admin", tags=["admin"], dependencies=[Depends(require_admin)],
                   responses=documented((401, ADMIN_ONLY)))


class CSVResponse(PlainTextResponse):
    media_type = "text/csv"


def _csv(body: str, filename: str) -> CSVResponse:
    return CSVResponse(body, headers={"Content-Disposition": f'attachment; filename="{filename}"'})


@router.get("/summary", response_model=Summary)
async def get_summary(db: DatabaseDep, protocol: ProtocolDep, settings: SettingsDep) -> Summary:
    """Started, completed, active and abandoned participants per condition."""
    return Summary(**await db.run(participants.summary, kind="read", protocol=protocol,
                                  active_minutes=settings.active_minutes))


@router.get("/export/responses.csv", response_class=CSVResponse)
async def export_responses(db: DatabaseDep) -> CSVResponse:
    """Every response, one row each (long format)."""
    return _csv(await db.run(export.csv_of, kind="read", rows=export.response_rows_from,
                             columns=export.RESPONSE_COLUMNS), "responses.csv")


@router.get("/export/participants.csv", response_class=CSVResponse)
async def export_participants(db: DatabaseDep) -> CSVResponse:
    """Every participant, worker ids replaced by a salted hash."""
    return _csv(await db.run(export.csv_of, kind="read", rows=export.participant_rows_from,
                             columns=export.PARTICIPANT_COLUMNS), "participants.csv")
