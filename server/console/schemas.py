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
    comprehension_failures_more: bool = Field(description="There are older ones (the export has every one).")
    questionnaire: list[FormRow] = Field(description="Questionnaire answers, the newest 200, oldest first.")
    questionnaire_more: bool


class Point(BaseModel):
    x: float
    y: float


class Pose(Point):
    heading: float = Field(description="Radians, counter-clockwise from +x (as the live socket's frames).")


class Decision(BaseModel):
    step: int = Field(description="The decision's number (1, 2, ...).")
    t: float = Field(description="Simulated seconds after it.")
    action: str = Field(description="forward, backward, rotate_cw, rotate_ccw or nothing (as the live socket's frames).")
    probs: list[float] = Field(description="The policy's action probabilities it was drawn from, in the actions' order.")
    robot: Pose = Field(description="The robot after the decision's step.")
    ball: Point | None
    cylinder: Point | None


class Press(BaseModel):
    step: int = Field(description="The decision shown when the press was taken (the live socket's ack.step).")
    value: int = Field(description="1, 4 or -1.")
    credited_step: int | None = Field(description="The decision the learner credited it to (None: none yet to credit).")
    probs_before: list[float] | None = Field(description="The policy at the credited decision just before the update.")
    probs_after: list[float] | None = Field(description="The policy at the credited decision just after the update.")
    reach: list[int] | None = Field(description="[first, last]: the decisions the press's credit reached (docs/console.md).")


class Timeline(BaseModel):
    """A live session re-run from its seed and stored log, as `coachlab replay` does (server.console.timeline)."""

    decisions: list[Decision]
    presses: list[Press]
