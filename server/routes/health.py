"""Liveness for load balancers and the Docker healthcheck."""

from fastapi import APIRouter

from server.deps import DatabaseDep
from server.errors import DB_FILE_GONE, DB_READ_ONLY, documented
from server.schemas import Health
from server.transactions import heartbeat

router = APIRouter(tags=["health"])


@router.get("/healthz", response_model=Health, responses=documented((503, DB_FILE_GONE), (503, DB_READ_ONLY)))
async def healthz(db: DatabaseDep) -> Health:
    """OK when the database answers and takes a write (and, on SQLite, its file is still the one opened)."""
    if db.file is not None:
        db.file.check(writable=True)
    return Health(database=await db.run(heartbeat))
