"""The tables of a study: who took part, every answer they gave, their check and questionnaire answers."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import (
    JSON,
    Boolean,
    Float,
    ForeignKey,
    Index,
    Integer,
    String,
    Text,
    UniqueConstraint,
    text,
)
from sqlalchemy.orm import Mapped, mapped_column, relationship

from server.core.db import Base
from server.studies.tables import Study


class Participant(Base):
    __tablename__ = "participants"
    __table_args__ = (UniqueConstraint("study", "platform", "worker_id", name="uq_participants_study_platform_worker"),
                      Index("ix_participants_study_status", "study", "status", "cohort", "condition", "started_at"))
    """The second: the console's monitor (migration console_0002)."""

    id: Mapped[str] = mapped_column(String(32), primary_key=True)
    token_hash: Mapped[str] = mapped_column(String(64), unique=True)
    platform: Mapped[str] = mapped_column(String(16))
    worker_id: Mapped[str | None] = mapped_column(String(128))
    assignment_id: Mapped[str | None] = mapped_column(String(128))
    hit_id: Mapped[str | None] = mapped_column(String(128))
    study_id: Mapped[str | None] = mapped_column(String(128))
    session_id: Mapped[str | None] = mapped_column(String(128))
    study: Mapped[str] = mapped_column(String(64), ForeignKey(Study.slug, name="fk_participants_study"), index=True)
    """The slug of the participant's study (server.studies; the default ones are `dog` and `robot`).
    A worker takes part once per study; a study's exclude_studies keeps out those of other studies."""
    condition: Mapped[str] = mapped_column(String(32), index=True)
    """The dog study's condition, or the robot study's algorithm."""
    cohort: Mapped[str] = mapped_column(String(16), default="live", index=True)
    """live, pilot (a trial run) or synthetic (simulated by `coachlab crowd`)."""
    prior_label: Mapped[str] = mapped_column(String(32))
    status: Mapped[str] = mapped_column(String(16), default="active", index=True)
    started_at: Mapped[datetime] = mapped_column()
    completed_at: Mapped[datetime | None] = mapped_column()
    completion_code: Mapped[str] = mapped_column(String(16))
    n_responses: Mapped[int] = mapped_column(Integer, default=0)
    shown_index: Mapped[int | None] = mapped_column(Integer)
    shown_at: Mapped[datetime | None] = mapped_column()

    responses: Mapped[list[Response]] = relationship(back_populates="participant", order_by="Response.trial_index")


class Response(Base):
    __tablename__ = "responses"
    __table_args__ = (UniqueConstraint("participant_id", "episode", "step", name="uq_responses_trial"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    participant_id: Mapped[str] = mapped_column(ForeignKey("participants.id", ondelete="CASCADE"), index=True)
    trial_index: Mapped[int] = mapped_column(Integer)
    condition: Mapped[str] = mapped_column(String(32))
    phase: Mapped[str] = mapped_column(String(16))
    episode: Mapped[int] = mapped_column(Integer)
    step: Mapped[int] = mapped_column(Integer)
    state: Mapped[list[int]] = mapped_column(JSON)
    action: Mapped[str] = mapped_column(String(16))
    next_state: Mapped[list[int]] = mapped_column(JSON)
    value: Mapped[float] = mapped_column(Float)
    touched: Mapped[bool] = mapped_column(Boolean)
    shown_at: Mapped[datetime | None] = mapped_column()
    answered_at: Mapped[datetime] = mapped_column()
    client_ms: Mapped[float | None] = mapped_column(Float)

    participant: Mapped[Participant] = relationship(back_populates="responses")


class FormAnswer(Base):
    """One answer to a comprehension-check question (per attempt) or a questionnaire item."""

    __tablename__ = "form_answers"
    __table_args__ = (UniqueConstraint("participant_id", "form", "attempt", "item", name="uq_form_answers_item"),
                      Index("ix_form_answers_wrong", "form", sqlite_where=text("correct = 0"),
                            postgresql_where=text("correct = false")))
    """The second: the console's monitor's wrong check answers (migration console_0002)."""

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    participant_id: Mapped[str] = mapped_column(ForeignKey("participants.id", ondelete="CASCADE"), index=True)
    form: Mapped[str] = mapped_column(String(16))
    """"comprehension" or "questionnaire"."""
    attempt: Mapped[int] = mapped_column(Integer)
    """1, 2, ... for the check; always 1 for the questionnaire."""
    item: Mapped[str] = mapped_column(String(64))
    answer: Mapped[str] = mapped_column(Text)
    correct: Mapped[bool | None] = mapped_column(Boolean)
    """The check's questions only."""
    answered_at: Mapped[datetime] = mapped_column()


class StudyMeta(Base):
    """Per-database secrets and facts: the salt for exported worker-id hashes, the study's facts (JSON)."""

    __tablename__ = "study_meta"

    key: Mapped[str] = mapped_column(String(64), primary_key=True)
    value: Mapped[str] = mapped_column(Text)
