"""The studies table: one row per study a researcher made (the two default ones, `dog` and `robot`, included)."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import JSON, String, Text
from sqlalchemy.orm import Mapped, mapped_column

from server.core.db import Base


class Study(Base):
    __tablename__ = "studies"

    slug: Mapped[str] = mapped_column(String(64), primary_key=True)
    """URL-safe, unique, chosen by the researcher: /s/{slug}/ is the study's participant page."""
    kind: Mapped[str] = mapped_column(String(8))
    """dog or robot: which page, protocol and participant path the study has."""
    title: Mapped[str] = mapped_column(Text, default="")
    protocol: Mapped[dict | None] = mapped_column(JSON)
    """The validated protocol of its kind, every field (study.dog.protocol.Protocol, study.robot_study.protocol.RobotProtocol).
    None only for a default study a server of this version has not served yet (migrated: `coachlab serve` fills it in)."""
    facts: Mapped[dict | None] = mapped_column(JSON)
    """What an analysis needs of the protocol (the dog's Protocol.facts(), exported as study.json); None as `protocol`."""
    status: Mapped[str] = mapped_column(String(8), default="draft")
    """draft, open, paused or closed (server.studies.service.TRANSITIONS)."""
    exclude_studies: Mapped[list[str]] = mapped_column(JSON, default=list)
    """Slugs of studies whose participants may not take part in this one."""
    created_at: Mapped[datetime] = mapped_column()
    opened_at: Mapped[datetime | None] = mapped_column()
    """When it was first opened."""
    closed_at: Mapped[datetime | None] = mapped_column()
