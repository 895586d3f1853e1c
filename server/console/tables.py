"""The console's tables: collaborator tokens (stored hashed), the audit log, and the replays' timelines."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import JSON, ForeignKey, Integer, LargeBinary, String, Text
from sqlalchemy.orm import Mapped, mapped_column

from server.core.db import Base


class CollaboratorToken(Base):
    """A token that sees only the studies it was made for (`coachlab token create --study SLUG[,SLUG]`)."""

    __tablename__ = "collaborator_tokens"

    id: Mapped[str] = mapped_column(String(16), primary_key=True)
    """Public: `coachlab token revoke ID`, and the first part of the token itself."""
    secret_hash: Mapped[str] = mapped_column(String(64))
    """SHA-256 of the token's 256-bit secret part (a random secret that long needs no slow hash)."""
    studies: Mapped[list[str]] = mapped_column(JSON)
    label: Mapped[str] = mapped_column(Text, default="")
    created_at: Mapped[datetime] = mapped_column()
    revoked_at: Mapped[datetime | None] = mapped_column()


class AuditEntry(Base):
    """One action that changed a study or took data out of it: who, what, when."""

    __tablename__ = "audit_log"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    at: Mapped[datetime] = mapped_column()
    actor: Mapped[str] = mapped_column(String(160))
    """"admin", "collaborator ID (label)" or "cli USER"."""
    action: Mapped[str] = mapped_column(String(16))
    """create, open, pause, close, change, copy, export, token-create or token-revoke."""
    study: Mapped[str | None] = mapped_column(String(64), index=True)
    detail: Mapped[dict] = mapped_column(JSON, default=dict)
    """What exactly: the files exported, the new status, the copy's slug, the token's id."""


class StoredTimeline(Base):
    """A live session's replay timeline (server/console/timeline.py), made once the session was released,
    so a replay opens with a read instead of a re-run. It is the session's as of (step, n_events): a
    session driven again later gets a new one."""

    __tablename__ = "live_timelines"

    session_id: Mapped[str] = mapped_column(ForeignKey("live_sessions.id", ondelete="CASCADE"), primary_key=True)
    step: Mapped[int] = mapped_column(Integer)
    n_events: Mapped[int] = mapped_column(Integer)
    body: Mapped[bytes | None] = mapped_column(LargeBinary)
    """The timeline's JSON, zlib-compressed; None: the stored log does not replay exactly (409)."""
    made_at: Mapped[datetime] = mapped_column()
