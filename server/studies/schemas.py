"""Request and response bodies of the studies' admin API (and `coachlab study --format json`)."""

from __future__ import annotations

from datetime import datetime
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from server.dog.schemas import StudyOut as StudyOutDog
from server.participants.schemas import ConditionSummary
from server.robot_study.schemas import RobotStudyOut

Kind = Literal["dog", "robot"]
Status = Literal["draft", "open", "paused", "closed"]


class StudyCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")

    slug: str = Field(pattern=r"^[a-z0-9][a-z0-9-]{0,63}$", max_length=64,
                      description="URL-safe and unique: 1 to 64 lowercase letters, digits and hyphens, the first a "
                                  "letter or digit.")
    kind: Kind = Field(description="dog or robot: the study's page, protocol and participant path.")
    title: str | None = Field(None, max_length=200, description="Default: the slug.")
    protocol: dict | None = Field(None, description="A protocol of the kind, as a --protocol / --robot-protocol file "
                                                    "holds it (default: the kind's default).")
    exclude_studies: list[str] = Field([], description="Studies whose participants may not take part in this one.")


class StudyCopy(BaseModel):
    model_config = ConfigDict(extra="forbid")

    slug: str = Field(pattern=r"^[a-z0-9][a-z0-9-]{0,63}$", max_length=64, description="The new study's slug.")
    title: str | None = Field(None, max_length=200, description="Default: the study's title with (copy).")


class StudyChange(BaseModel):
    model_config = ConfigDict(extra="forbid")

    status: Status | None = Field(None, description="draft -> open | closed; open -> paused | closed; paused -> "
                                                    "open | closed; closed stays closed.")
    title: str | None = Field(None, max_length=200)
    exclude_studies: list[str] | None = None
    protocol: dict | None = Field(None, description="A new protocol: only while the study is a draft or has no "
                                                    "live participants yet.")


class StudyOut(BaseModel):
    slug: str
    kind: Kind
    title: str
    status: Status
    exclude_studies: list[str]
    created_at: datetime
    opened_at: datetime | None
    closed_at: datetime | None
    counts: dict[str, dict[str, ConditionSummary]] = Field(
        description="cohort -> condition -> started, completed, active and abandoned participants.")


class StudyDetail(StudyOut):
    protocol: dict = Field(description="The protocol as given ({}: the kind's default).")
    facts: dict | None = Field(description="What an analysis needs of the protocol (study.json).")


class StudyHead(BaseModel):
    slug: str
    kind: Kind
    title: str
    status: Status
    notice: str | None = Field(description="Unless the study is open: why it takes no new participants (a sentence).")


class DogStudyPage(StudyHead, StudyOutDog):
    """A dog study's page: GET /api/study's body, with the study's slug, kind, title and status."""


class RobotStudyPage(StudyHead, RobotStudyOut):
    """A robot study's page: GET /api/robot-study's body, with the study's slug, kind, title and status."""
