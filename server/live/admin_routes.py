"""The researcher's side of live sessions: the listing, the CSV exports and this worker's tick statistics."""

from fastapi import APIRouter, Depends, Request

from server.core.deps import DatabaseDep, require_admin
from server.core.errors import ADMIN_ONLY, documented
from server.core.export import CSVResponse, csv_export
from server.live import export as live_export
from server.live.schemas import LiveSessionSummary, LiveStats

router = APIRouter(prefix="/api/admin", tags=["admin"], dependencies=[Depends(require_admin)],
                   responses=documented((401, ADMIN_ONLY)))


@router.get("/live-sessions", response_model=list[LiveSessionSummary])
async def list_live_sessions(db: DatabaseDep) -> list[LiveSessionSummary]:
    """Every live session, newest first, with its step, counters and whether a worker runs it."""
    return [LiveSessionSummary(**row) for row in await db.run(live_export.summaries_from, kind="read")]


@router.get("/export/live_sessions.csv", response_class=CSVResponse)
async def export_live_sessions(db: DatabaseDep) -> CSVResponse:
    """Every live session, one row each."""
    return await csv_export(db, live_export.session_rows_from, live_export.SESSION_COLUMNS, "live_sessions.csv")


@router.get("/export/live_events.csv", response_class=CSVResponse)
async def export_live_events(db: DatabaseDep) -> CSVResponse:
    """Every stored event of every live session, in order (feedback with its credit)."""
    return await csv_export(db, live_export.event_rows_from, live_export.EVENT_COLUMNS, "live_events.csv")


@router.get("/live-stats", response_model=LiveStats)
def live_stats(request: Request, reset: bool = False) -> LiveStats:
    """This worker's tick lateness, frames, bytes and CPU since the last reset (for tests/bench/bench_live.py)."""
    runner = request.app.state.live
    out = LiveStats(**runner.stats.summary(runner.owner, len(runner.drivers)))
    if reset:
        runner.reset_stats()
    return out
