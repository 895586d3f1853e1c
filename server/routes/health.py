"""Liveness for load balancers and the Docker healthcheck."""

from fastapi import APIRouter
from sqlalchemy import text

from server.deps import SessionDep
from server.schemas import Health

router = APIRouter(tags=["health"])


@router.get("/healthz", response_model=Health)
def healthz(session: SessionDep) -> Health:
    """OK when the database answers."""
    session.execute(text("SELECT 1"))
    return Health(database=session.get_bind().dialect.name)
