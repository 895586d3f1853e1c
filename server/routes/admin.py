"""The researcher's side: progress per condition and the CSV exports."""

from fastapi import APIRouter, Depends, Request
from fastapi.responses import PlainTextResponse

from server import export, participants
from server.deps import ProtocolDep, SessionDep, require_admin
from server.schemas import Summary

router = APIRouter(prefix="/api/admin", tags=["admin"], dependencies=[Depends(require_admin)])


def _csv(body: str, filename: str) -> PlainTextResponse:
    return PlainTextResponse(body, media_type="text/csv; charset=utf-8",
                             headers={"Content-Disposition": f'attachment; filename="{filename}"'})


@router.get("/summary", response_model=Summary)
def get_summary(session: SessionDep, protocol: ProtocolDep, request: Request) -> Summary:
    """Started, completed, active and abandoned participants per condition."""
    return Summary(**participants.summary(session=session, protocol=protocol,
                                          active_minutes=request.app.state.settings.active_minutes))


@router.get("/export/responses.csv", response_class=PlainTextResponse)
def export_responses(session: SessionDep) -> PlainTextResponse:
    """Every response, one row each (long format)."""
    return _csv(export.to_csv(export.response_rows_from(session), export.RESPONSE_COLUMNS), "responses.csv")


@router.get("/export/participants.csv", response_class=PlainTextResponse)
def export_participants(session: SessionDep) -> PlainTextResponse:
    """Every participant, worker ids replaced by a salted hash."""
    return _csv(export.to_csv(export.participant_rows_from(session), export.PARTICIPANT_COLUMNS), "participants.csv")
