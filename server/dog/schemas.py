"""Request and response bodies of the dog study's HTTP API (the public contract, see docs/dog-study.md)."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from server.participants.schemas import INT32_MAX, Done, whole_number
from study.dog.protocol import SLIDER_LABELS, SLIDER_MAX, SLIDER_MIN, Cell, Layout
from study.dog.texts import Texts

Phase = Literal["tutorial", "training"]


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


class QuestionnaireDue(BaseModel):
    phase: Literal["questionnaire"] = "questionnaire"


class Answer(BaseModel):
    """Strict: "10" or true is not a number; the slider sends numbers."""

    model_config = ConfigDict(extra="forbid", strict=True)

    episode: whole_number(ge=0, le=INT32_MAX)
    step: whole_number(ge=0, le=INT32_MAX)
    value: float = Field(ge=SLIDER_MIN, le=SLIDER_MAX, allow_inf_nan=False)
    touched: bool = False
    client_ms: float | None = Field(None, ge=0, le=1e12, allow_inf_nan=False)


class Recorded(BaseModel):
    episode: int
    step: int
    value: float
    answered_at: str
    remaining: int = Field(description="Trials still to answer after this one.")
    next: TrialOut | QuestionnaireDue | Done = Field(
        description="What GET .../trial would answer now: the next trial, the questionnaire or the completion code.")


class StudyOut(BaseModel):
    """What the page needs to render the study."""

    layout: Layout
    examples: dict[str, list[Cell]] = Field(description="Example behaviour name -> the cells it visits, start first.")
    example_order: list[str]
    slider_min: int = SLIDER_MIN
    slider_max: int = SLIDER_MAX
    slider_labels: dict[int, str] = SLIDER_LABELS
    final_episode: int
    texts: Texts = Field(description="Every text of the page (the check's right answers left out).")
