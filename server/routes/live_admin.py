"""The researcher's side of live sessions: the listing, the CSV exports and this worker's tick statistics."""

from fastapi import APIRouter, Depends, Request

from server import export
from server.deps import ReadSessionDep, require_admin
from server.errors import ADMIN_ONLY, documented
from server.live import export as live_export
from server.live.schemas import LiveSessionSummary, LiveStats
from server.routes.admin import CSVResponse, _csv

router = APIRouter(prefix="/api/admin", tags=["admin"], dependencies=[Depends(require_admin)],
                   responses=documented((401, ADMIN_ONLY)))


@router.get("/live-sessions", response_model=list[LiveSessionSummary])
def list_live_sessions(session: ReadSessionDep) -> list[LiveSessionSummary]:
    """Every live session, newest first, with its step, counters and whether a worker runs it."""
    return [LiveSessionSummary(**row) for row in live_export.summaries_from(session)]


@router.get("/export/live_sessions.csv", response_class=CSVResponse)
def export_live_sessions(session: ReadSessionDep) -> CSVResponse:
    """Every live session, one row each."""
    return _csv(export.to_csv(live_export.session_rows_from(session), live_export.SESSION_COLUMNS), "live_sessions.csv")


@router.get("/export/live_events.csv", response_class=CSVResponse)
def export_live_events(session: ReadSessionDep) -> CSVResponse:
    """Every stored event of every live session, in order (feedback with its credit)."""
    return _csv(export.to_csv(live_export.event_rows_from(session), live_export.EVENT_COLUMNS), "live_events.csv")


@router.get("/live-stats", response_model=LiveStats)
def live_stats(request: Request, reset: bool = False) -> LiveStats:
    """This worker's tick lateness, frames, bytes and CPU since the last reset (for tests/bench/bench_live.py)."""
    runner = request.app.state.live
    out = LiveStats(**runner.stats.summary(runner.owner, len(runner.drivers)))
    if reset:
        runner.reset_stats()
    return out
