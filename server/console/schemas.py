"""Response bodies of the console's API (docs/console.md)."""

from __future__ import annotations

from datetime import datetime
from typing import Literal

from pydantic import BaseModel, Field


class WhoAmI(BaseModel):
    role: Literal["admin", "collaborator"]
    studies: list[str] = Field(description="The studies this token may see (every study for the admin).")


class AuditRow(BaseModel):
    id: int
    at: datetime
    actor: str = Field(description='"admin", "collaborator ID (label)" or "cli USER".')
    action: str = Field(description="create, open, pause, close, change, copy, export, token-create or token-revoke.")
    study: str | None
    detail: dict


class TokenOut(BaseModel):
    id: str
    studies: list[str]
    label: str
    created_at: datetime
    revoked_at: datetime | None
