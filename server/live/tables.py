"""The live sessions' tables: each session, its events, its action log and its latest checkpoint.

A session is its seed and settings plus its log (docs/live.md): `live_events` holds every
change a driver made, with the step it was applied at; `live_actions` the action of every
decision, in chunks; `live_checkpoints` one snapshot per session to recover from quickly.
The session row carries the stored step (the end of the action log), the counters the
API reports and the lease of the worker that runs it.
"""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import (
    JSON,
    Boolean,
    Float,
    ForeignKey,
    Integer,
    LargeBinary,
    String,
    Text,
    UniqueConstraint,
)
from sqlalchemy.orm import Mapped, mapped_column

from server.core.db import Base


class LiveSessionRow(Base):
    __tablename__ = "live_sessions"

    id: Mapped[str] = mapped_column(String(32), primary_key=True)
    token_hash: Mapped[str] = mapped_column(String(64), unique=True)
    algorithm: Mapped[str] = mapped_column(String(16))
    seed: Mapped[int] = mapped_column(Integer)
    label: Mapped[str | None] = mapped_column(String(128))
    agent_config: Mapped[dict] = mapped_column(JSON)
    reading: Mapped[str] = mapped_column(String(16), default="paper")
    """The reading of the robot it was made under (study.robot.readings): "paper" or "authors"."""
    robot_config: Mapped[dict | None] = mapped_column(JSON)
    """The robot's settings (RobotConfig fields); None: the defaults (sessions made before readings)."""
    limit_step: Mapped[int | None] = mapped_column(Integer)
    """The session's last decision (a time budget, e.g. the robot study's); None: no end."""
    created_at: Mapped[datetime] = mapped_column()
    updated_at: Mapped[datetime] = mapped_column()
    step: Mapped[int] = mapped_column(Integer, default=0)
    t: Mapped[float] = mapped_column(Float, default=0.0)
    paused: Mapped[bool] = mapped_column(Boolean, default=False)
    mode: Mapped[str] = mapped_column(String(8), default="train")
    n_plus1: Mapped[int] = mapped_column(Integer, default=0)
    n_plus4: Mapped[int] = mapped_column(Integer, default=0)
    n_minus1: Mapped[int] = mapped_column(Integer, default=0)
    n_events: Mapped[int] = mapped_column(Integer, default=0)
    lease_owner: Mapped[str | None] = mapped_column(String(96))
    lease_until: Mapped[datetime | None] = mapped_column()


class LiveEventRow(Base):
    __tablename__ = "live_events"
    __table_args__ = (UniqueConstraint("session_id", "seq", name="uq_live_events_seq"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    session_id: Mapped[str] = mapped_column(ForeignKey("live_sessions.id", ondelete="CASCADE"), index=True)
    seq: Mapped[int] = mapped_column(Integer)
    step: Mapped[int] = mapped_column(Integer)
    kind: Mapped[str] = mapped_column(String(16))
    value: Mapped[float | None] = mapped_column(Float)
    x: Mapped[float | None] = mapped_column(Float)
    y: Mapped[float | None] = mapped_column(Float)
    heading: Mapped[float | None] = mapped_column(Float)
    mode: Mapped[str | None] = mapped_column(String(8))
    credited_step: Mapped[int | None] = mapped_column(Integer)
    trace: Mapped[float | None] = mapped_column(Float)
    probs: Mapped[list | None] = mapped_column(JSON)
    shares: Mapped[list | None] = mapped_column(JSON)
    received_at: Mapped[datetime] = mapped_column()


class LiveActionsRow(Base):
    __tablename__ = "live_actions"

    session_id: Mapped[str] = mapped_column(ForeignKey("live_sessions.id", ondelete="CASCADE"), primary_key=True)
    first_step: Mapped[int] = mapped_column(Integer, primary_key=True)
    actions: Mapped[str] = mapped_column(Text)
    """One digit per decision from first_step on: the index of the action in ACTIONS."""


class LiveCheckpointRow(Base):
    __tablename__ = "live_checkpoints"

    session_id: Mapped[str] = mapped_column(ForeignKey("live_sessions.id", ondelete="CASCADE"), primary_key=True)
    step: Mapped[int] = mapped_column(Integer)
    seq: Mapped[int] = mapped_column(Integer)
    """The last event the snapshot includes."""
    data: Mapped[bytes] = mapped_column(LargeBinary)
    created_at: Mapped[datetime] = mapped_column()
