"""Liveness for load balancers and the Docker healthcheck."""

from typing import Literal

from fastapi import APIRouter
from pydantic import BaseModel

from server.core.deps import DatabaseDep
from server.core.errors import DB_FILE_GONE, DB_READ_ONLY, documented
from server.core.transactions import heartbeat


class Health(BaseModel):
    status: Literal["ok"] = "ok"
    database: str


router = APIRouter(tags=["health"])


@router.get("/healthz", response_model=Health, responses=documented((503, DB_FILE_GONE), (503, DB_READ_ONLY)))
async def healthz(db: DatabaseDep) -> Health:
    """OK when the database answers and takes a write (and, on SQLite, its file is still the one opened)."""
    if db.file is not None:
        db.file.check(writable=True)
    return Health(database=await db.run(heartbeat))
