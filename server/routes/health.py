"""Liveness for load balancers and the Docker healthcheck."""

from fastapi import APIRouter

from server.deps import DatabaseDep
from server.schemas import Health
from server.transactions import ping

router = APIRouter(tags=["health"])


@router.get("/healthz", response_model=Health)
async def healthz(db: DatabaseDep) -> Health:
    """OK when the database answers."""
    return Health(database=await db.run(ping, kind="read"))
