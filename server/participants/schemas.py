"""Request and response bodies every study's participants share: registration, eligibility, the forms, completion."""

from __future__ import annotations

import re
import unicodedata
from typing import Annotated, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    model_validator,
)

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


def _whole(value):
    """A float with no fractional part as the int it is; anything else as it came, for the int check."""
    return int(value) if isinstance(value, float) and value.is_integer() else value


def whole_number(**bounds):
    """The type of an integer field of a request body, within Field's `bounds` (ge, le, lt):
    `3`, `3.0` and `3e0` are the same number, 3.

    JSON has one kind of number, and JSON Schema (2020-12) counts one with a zero fractional part
    as an integer: the document's `"type": "integer"` admits 20910.0, and a client whose numbers
    are floats (Python's json writes a float 3 as `3.0`) sends it. A schema cannot say "integer
    literals only" (no validator or generator could honour it), so the server takes what the
    schema says: a whole number however written. A fraction (1.5), a string ("3") or a boolean is
    still refused, as the strict models refuse them. The bounds keep every value below 2**53,
    where a float holds each whole number exactly.

    The bounds come before the validator: after it, pydantic writes them into the schema of an
    optional field as `ge` and `lt`, which JSON Schema does not know."""
    return Annotated[int, Field(**bounds), BeforeValidator(_whole)]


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

    attempt: whole_number(ge=1, le=100) = Field(description="1 for the first try; a repeat of a stored attempt is a retry.")
    answers: dict[str, str] = Field(description="Question id -> the chosen choice, every question.")


class CheckResult(BaseModel):
    attempt: int
    passed: bool


class QuestionnaireAnswers(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)

    answers: dict[str, Annotated[str, Field(max_length=2000)] | whole_number()] = Field(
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

