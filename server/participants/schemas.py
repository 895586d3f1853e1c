"""Request and response bodies every study's participants share: registration, eligibility, the forms, completion."""

from __future__ import annotations

import re
import unicodedata
from typing import Annotated, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator

Platform = Literal["mturk", "prolific", "direct"]
Cohort = Literal["live", "pilot", "synthetic"]
ID_CHARS = r"[^\u0000-\u001f\u007f-\u009f\u200b-\u200f\u2028-\u202e\u2060-\u2069\ufeff]*"
ID_PATTERN = f"^{ID_CHARS}$"
"""Ids hold no control characters, line or paragraph separators, zero-width or bidi controls."""
WORKER_CASE = {"mturk": str.upper, "prolific": str.lower}
"""Worker ids fold case where the platform's ids have one case: MTurk's are upper-case
letters and digits, Prolific's lower-case hex; a direct link's id is kept as typed."""


def _printable(value: str | None) -> str | None:
    """Refuse what ID_PATTERN excludes (and lone surrogates) anywhere, ends included; then trim,
    and a blank id becomes None."""
    if value is None:
        return None
    if not re.fullmatch(ID_CHARS, value) or any(unicodedata.category(ch) == "Cs" for ch in value):
        raise ValueError("ids may not contain control characters or line breaks")
    return value.strip() or None


PlatformId = Annotated[str | None, Field(max_length=128, json_schema_extra={"pattern": ID_PATTERN}),
                       AfterValidator(_printable)]
PREVIEW = "ASSIGNMENT_ID_NOT_AVAILABLE"
"""The assignment id MTurk gives a worker previewing a HIT (who has not accepted it)."""
INT32_MAX = 2**31 - 1
"""The largest value an INTEGER column holds on every backend (PostgreSQL's is 32-bit)."""


class Registration(BaseModel):
    """Ids are trimmed and blank ones dropped; worker ids fold case per platform (`WORKER_CASE`)."""

    model_config = ConfigDict(extra="forbid", json_schema_extra={
        "description": "worker_id is required (not blank) for platforms mturk and prolific; "
                       "an MTurk preview (assignment_id ASSIGNMENT_ID_NOT_AVAILABLE) cannot register.",
        "if": {"properties": {"platform": {"enum": ["mturk", "prolific"]}}, "required": ["platform"]},
        "then": {"required": ["worker_id"], "properties": {"worker_id": {"type": "string", "pattern": "\\S"}}},
        "allOf": [{"if": {"properties": {"platform": {"const": "mturk"}}, "required": ["platform"]},
                   "then": {"properties": {"assignment_id": {"not": {"type": "string", "pattern": f"^\\s*{PREVIEW}\\s*$"}}}}}],
    })

    platform: Platform
    worker_id: PlatformId = None
    assignment_id: PlatformId = None
    hit_id: PlatformId = None
    study_id: PlatformId = None
    session_id: PlatformId = None
    cohort: Cohort | None = Field(None, description="pilot (a trial link) or synthetic (simulated); default the server's.")

    @model_validator(mode="after")
    def _worker_for_platforms(self) -> Registration:
        if self.platform != "direct" and not self.worker_id:
            raise ValueError(f"worker_id is required for platform {self.platform}")
        if self.worker_id and self.platform in WORKER_CASE:
            self.worker_id = WORKER_CASE[self.platform](self.worker_id)
        if self.platform == "mturk" and self.assignment_id == PREVIEW:
            raise ValueError("a Mechanical Turk preview cannot register: accept the HIT first")
        return self


class Registered(BaseModel):
    participant_id: str
    token: str
    condition: str
    prior_label: str
    cohort: Cohort


class Eligibility(BaseModel):
    status: Literal["new", "resume"] = Field(description="new: may register; resume: the token's own participant.")


class Done(BaseModel):
    phase: Literal["done"] = "done"
    completion_code: str
    redirect_url: str | None = Field(None, description="Prolific participants only: the study's completion link.")
    assignment_id: str | None = Field(None, description="MTurk participants only: the assignment that completed.")


class CheckAttempt(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)

    attempt: int = Field(ge=1, le=100, description="1 for the first try; a repeat of a stored attempt is a retry.")
    answers: dict[str, str] = Field(description="Question id -> the chosen choice, every question.")


class CheckResult(BaseModel):
    attempt: int
    passed: bool


class QuestionnaireAnswers(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)

    answers: dict[str, Annotated[str, Field(max_length=2000)] | int] = Field(
        description="Item id -> text, a choice, or a whole number on the scale; optional items may be left out.")


class QuestionnaireStored(BaseModel):
    items: int


class ConditionSummary(BaseModel):
    started: int
    completed: int
    active: int
    abandoned: int


class Summary(BaseModel):
    conditions: dict[str, ConditionSummary]
    responses: int
    cohorts: dict[str, int] = Field(description="Participants started per cohort (live, pilot, synthetic).")

