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


class Count(BaseModel):
    started: int
    completed: int
    active: int
    abandoned: int


class Person(BaseModel):
    participant_id: str
    condition: str
    cohort: str
    screen: str = Field(description="instructions, trials or questionnaire (dog); the run's phase (robot).")
    phase: str | None = Field(description="The dog's trial phase (tutorial, training) or the robot run's phase.")
    trial: int | None = Field(description="Trial k of `trials` (dog), test episode k (robot, testing).")
    trials: int | None
    live_session_id: str | None = Field(description="The live session they are in now (robot: practice, training).")
    live_step: int | None = Field(description="That session's stored step (stored at least once a second).")
    last_seen: datetime
    idle_seconds: float


class FormRow(BaseModel):
    participant_id: str
    attempt: int | None = None
    item: str
    answer: str
    at: datetime


class Monitor(BaseModel):
    study: str
    kind: str
    status: str
    at: datetime = Field(description="When this was computed (the server's clock).")
    inactive_minutes: float = Field(description="No sign of life for this long and a participant has dropped out.")
    counts: dict[str, dict[str, Count]] = Field(description="cohort -> condition -> counts (as GET /api/admin/studies).")
    median_seconds: float | None = Field(description="Median seconds from start to completion, over every cohort.")
    median_seconds_by: dict[str, dict[str, float]] = Field(description="cohort -> condition -> the same median.")
    present: list[Person] = Field(description="Those in the study now (not finished, seen lately), latest first.")
    dropped: list[Person] = Field(description="Those who did not finish and were not seen for inactive_minutes.")
    dropped_count: int
    comprehension_failures: list[FormRow] = Field(description="Wrong answers to the check, the newest 200, oldest first.")
    comprehension_failures_count: int
    questionnaire: list[FormRow] = Field(description="Questionnaire answers, the newest 200, oldest first.")
    questionnaire_count: int
