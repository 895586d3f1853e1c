"""Request and response bodies of the HTTP API (the public contract, see docs/dog-study.md)."""

from __future__ import annotations

import re
import unicodedata
from typing import Annotated, Literal

from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field, model_validator

from study.protocol import SLIDER_LABELS, SLIDER_MAX, SLIDER_MIN, Cell, Layout

Platform = Literal["mturk", "prolific", "direct"]
Phase = Literal["tutorial", "training"]
INT32_MAX = 2**31 - 1
"""The largest value an INTEGER column holds on every backend."""
WORKER_CASE = {"mturk": str.upper, "prolific": str.lower}
"""Worker ids fold case where the platform's ids have one case: MTurk's are upper-case
letters and digits, Prolific's lower-case hex; a direct link's id is kept as typed."""


ID_PATTERN = r"^[^\u0000-\u001f\u007f-\u009f\u200b-\u200f\u2028-\u202e\u2060-\u2069\ufeff]*$"
"""Ids hold no control characters, line or paragraph separators, zero-width or bidi controls."""


def _printable(value: str | None) -> str | None:
    """Refuse what ID_PATTERN excludes (and lone surrogates) anywhere, ends included; then trim,
    and a blank id becomes None."""
    if value is None:
        return None
    if not re.match(ID_PATTERN, value) or any(unicodedata.category(ch) == "Cs" for ch in value):
        raise ValueError("ids may not contain control characters or line breaks")
    return value.strip() or None


PlatformId = Annotated[str | None, Field(max_length=128, json_schema_extra={"pattern": ID_PATTERN}),
                       AfterValidator(_printable)]


class Registration(BaseModel):
    """Ids are trimmed and blank ones dropped; worker ids fold case per platform (`WORKER_CASE`)."""

    model_config = ConfigDict(extra="forbid", json_schema_extra={
        "description": "worker_id is required (not blank) for platforms mturk and prolific; "
                       "an MTurk preview (assignment_id ASSIGNMENT_ID_NOT_AVAILABLE) cannot register.",
        "if": {"properties": {"platform": {"enum": ["mturk", "prolific"]}}, "required": ["platform"]},
        "then": {"required": ["worker_id"], "properties": {"worker_id": {"type": "string", "pattern": "\\S"}}},
    })

    platform: Platform
    worker_id: PlatformId = None
    assignment_id: PlatformId = None
    hit_id: PlatformId = None
    study_id: PlatformId = None
    session_id: PlatformId = None

    @model_validator(mode="after")
    def _worker_for_platforms(self) -> Registration:
        if self.platform != "direct" and not self.worker_id:
            raise ValueError(f"worker_id is required for platform {self.platform}")
        if self.worker_id and self.platform in WORKER_CASE:
            self.worker_id = WORKER_CASE[self.platform](self.worker_id)
        if self.platform == "mturk" and self.assignment_id == "ASSIGNMENT_ID_NOT_AVAILABLE":
            raise ValueError("a Mechanical Turk preview cannot register: accept the HIT first")
        return self


class Registered(BaseModel):
    participant_id: str
    token: str
    condition: str
    prior_label: str


class TrialOut(BaseModel):
    phase: Phase
    episode: int
    step: int
    state: Cell
    action: str
    next_state: Cell
    enters_green: bool
    reaches_goal: bool
    index: int = Field(description="0-based position of this trial in the participant's sequence.")
    total: int = Field(description="How many trials the participant answers in all.")


class Done(BaseModel):
    phase: Literal["done"] = "done"
    completion_code: str
    redirect_url: str | None = Field(None, description="Prolific participants only: the study's completion link.")


def _whole(value):
    """JSON Schema counts 3.0 as an integer; so do we (true and "3" stay refused)."""
    return int(value) if isinstance(value, float) and value.is_integer() else value


WholeNumber = Annotated[int, Field(ge=0, le=INT32_MAX), BeforeValidator(_whole)]


class Answer(BaseModel):
    """Strict: "10" or true is not a number; the slider sends numbers."""

    model_config = ConfigDict(extra="forbid", strict=True)

    episode: WholeNumber
    step: WholeNumber
    value: float = Field(ge=SLIDER_MIN, le=SLIDER_MAX, allow_inf_nan=False)
    touched: bool = False
    client_ms: float | None = Field(None, ge=0, le=1e12, allow_inf_nan=False)


class Recorded(BaseModel):
    episode: int
    step: int
    value: float
    answered_at: str
    remaining: int = Field(description="Trials still to answer after this one.")
    next: TrialOut | Done = Field(description="What GET .../trial would answer now: the next trial or the completion code.")


class StudyOut(BaseModel):
    """What the page needs to render the study."""

    layout: Layout
    examples: dict[str, list[Cell]] = Field(description="Example behaviour name -> the cells it visits, start first.")
    example_order: list[str]
    slider_min: int = SLIDER_MIN
    slider_max: int = SLIDER_MAX
    slider_labels: dict[int, str] = SLIDER_LABELS
    final_episode: int


class ConditionSummary(BaseModel):
    started: int
    completed: int
    active: int
    abandoned: int


class Summary(BaseModel):
    conditions: dict[str, ConditionSummary]
    responses: int


class Health(BaseModel):
    status: Literal["ok"] = "ok"
    database: str
