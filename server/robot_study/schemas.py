"""Request and response bodies of the robot study's API (docs/robot-study.md)."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from server.participants.schemas import Done, Registration

OWN_BUDGET_RULE = {
    "if": {"anyOf": [{"required": [name], "properties": {name: {"type": "number"}}}
                     for name in ("budget_seconds", "practice_seconds")]},
    "then": {"required": ["platform", "cohort"],
             "properties": {"platform": {"const": "direct"}, "cohort": {"const": "synthetic"}}},
}
"""JSON Schema for the service's OWN_BUDGET refusal: a budget (not null) needs platform direct and cohort synthetic."""


def _with_own_budget(schema: dict) -> None:
    rules = Registration.model_config["json_schema_extra"]
    schema.update(rules, allOf=[*rules["allOf"], OWN_BUDGET_RULE], description=(
        f"{rules['description']} budget_seconds and practice_seconds are for cohort synthetic from platform direct only."))


class RobotRegistration(Registration):
    """The dog study's registration; a synthetic participant from a direct link may bring budgets of its own."""

    model_config = ConfigDict(json_schema_extra=_with_own_budget)

    budget_seconds: float | None = Field(None, ge=5, le=3600, strict=True, description="Synthetic runs only: the training time.")
    practice_seconds: float | None = Field(None, ge=1, le=600, strict=True, description="Synthetic runs only: the practice time.")

    def registration(self) -> Registration:
        return Registration(**self.model_dump(exclude={"budget_seconds", "practice_seconds"}))


class RobotRegistered(BaseModel):
    participant_id: str
    token: str
    cohort: Literal["live", "pilot", "synthetic"]


class LiveHandle(BaseModel):
    session_id: str
    token: str = Field(description="For GET /api/live-sessions/{id} and WS /ws/live/{id}?token=.")
    limit_step: int | None = Field(description="The session's last decision: its time budget.")
    step: int
    t: float


class TestProgress(BaseModel):
    episodes: int
    done: int = Field(description="Test episodes computed so far.")
    score: float | None = Field(description="Share of the episodes the robot did, once all are done.")
    playback_speed: float


class RobotState(BaseModel):
    participant_id: str
    phase: Literal["practice", "training", "testing", "questionnaire", "done"]
    behavior: str
    objects: list[str] = Field(description="What the participant may move: ball (and cylinder).")
    cohort: str
    practice: LiveHandle
    training: LiveHandle | None
    test: TestProgress
    done: Done | None = Field(description="Once done: the completion code and where it goes.")
    debrief: dict | None = Field(description="Once done: the debrief with the algorithm revealed.")
    algorithm: str | None = Field(description="Once done: the algorithm the robot learned with.")


class TestEpisodeOut(BaseModel):
    k: int
    success: bool
    seconds: float
    frames: list[list[float | None]] = Field(description="[t, robot x, y, heading, ball x, y, cylinder x, y] (m, rad).")


class TestEpisodes(BaseModel):
    episodes: list[TestEpisodeOut]
    total: int
    score: float | None


class RobotStudyOut(BaseModel):
    behavior: str
    objects: list[str]
    budget_seconds: float
    practice_seconds: float
    test_episodes: int
    playback_speed: float
    credit_indicator: bool = Field(False, description="Show what each press was credited to (the ack's `credited`).")
    texts: dict = Field(description="Every text of the page, the figures filled in ({algorithm} waits for the end).")
