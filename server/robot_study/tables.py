"""The robot study's tables: each participant's run (phase, live sessions, score, curve) and the test's episodes.

The participant is a row of `participants` (study "robot", condition = the algorithm),
so assignment, cohorts, platform rules and the questionnaire are the dog study's. Their
practice and training are live sessions (server/live/); the training session's event
log is the record of every press.
"""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import JSON, Boolean, Float, ForeignKey, Integer, String, Text
from sqlalchemy.orm import Mapped, mapped_column

from server.core.db import Base

PHASES = ("practice", "training", "testing", "questionnaire", "done")


class RobotRun(Base):
    __tablename__ = "robot_runs"

    participant_id: Mapped[str] = mapped_column(ForeignKey("participants.id", ondelete="CASCADE"), primary_key=True)
    behavior: Mapped[str] = mapped_column(String(16))
    phase: Mapped[str] = mapped_column(String(16), default="practice", index=True)
    """One of PHASES."""
    practice_step: Mapped[int] = mapped_column(Integer)
    budget_step: Mapped[int] = mapped_column(Integer)
    """The practice's and the training's last decisions (their time budgets)."""
    practice_session_id: Mapped[str] = mapped_column(ForeignKey("live_sessions.id"))
    training_session_id: Mapped[str | None] = mapped_column(ForeignKey("live_sessions.id"))
    test_episodes: Mapped[int] = mapped_column(Integer)
    score: Mapped[float | None] = mapped_column(Float)
    """Share of the test's episodes the robot did."""
    curve: Mapped[list | None] = mapped_column(JSON)
    """[{"t", "step", "success"}, ...]: the probe set's success share along the training."""
    curve_error: Mapped[str | None] = mapped_column(Text)
    """Why the curve could not be measured (the replay disagreed with the log)."""
    created_at: Mapped[datetime] = mapped_column()
    updated_at: Mapped[datetime] = mapped_column()


class RobotTestEpisode(Base):
    __tablename__ = "robot_test_episodes"

    participant_id: Mapped[str] = mapped_column(ForeignKey("participants.id", ondelete="CASCADE"), primary_key=True)
    k: Mapped[int] = mapped_column(Integer, primary_key=True)
    success: Mapped[bool] = mapped_column(Boolean)
    seconds: Mapped[float] = mapped_column(Float)
    frames: Mapped[list] = mapped_column(JSON)
    """The poses the page replays (study.robot_study.evaluation.WatchedEpisode.frames)."""
