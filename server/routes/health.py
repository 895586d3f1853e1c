"""Liveness for load balancers and the Docker healthcheck."""

from fastapi import APIRouter

from server.db import ping
from server.deps import ReadSessionDep
from server.schemas import Health

router = APIRouter(tags=["health"])


@router.get("/healthz", response_model=Health)
def healthz(session: ReadSessionDep) -> Health:
    """OK when the database answers."""
    return Health(database=ping(session))
