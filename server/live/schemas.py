"""Request and response bodies of the live-session API (docs/live.md), and its stable error details."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from server.participants.schemas import whole_number
from study.robot.turtlebot import TurtleBotEnv

UNKNOWN_LIVE = "unknown live session"
LIVE_CREATE = "live sessions need the admin token or a participant's token"
LIVE_CREATE_ADMIN = "live sessions need the admin token"


class LiveCreate(BaseModel):
    """Strict: "coach" or "tamer", an integer seed, a short label, the reading; nothing else."""

    model_config = ConfigDict(extra="forbid", strict=True)

    algorithm: Literal["coach", "tamer"]
    seed: whole_number(ge=0, lt=2**31) | None = Field(
        None, description="Seeds the scene and the learner; the server picks one if absent.")
    label: str | None = Field(None, max_length=128, description="A name for the researcher's records.")
    reading: Literal["paper", "authors", "live"] = Field(
        "paper", description="The robot as the paper's text describes it, as the authors' public code runs it, "
                             "or `live`: the COACH people can teach in a few minutes (the /live/ page's default; "
                             "docs/robot.md).")


class LiveCreated(BaseModel):
    session_id: str
    token: str = Field(description="Bearer token for this session's GET and its socket (?token=).")


class LiveStatus(BaseModel):
    session_id: str
    algorithm: str
    step: int = Field(description="Decisions taken so far.")
    t: float = Field(description="Simulated seconds.")
    paused: bool
    mode: Literal["train", "test"]
    feedback: dict[str, int] = Field(description='Acknowledged presses: {"+1": n, "+4": n, "-1": n}.')
    arena: float = Field(TurtleBotEnv.ARENA, description="The arena's side, m: x and y run from -arena/2 to arena/2.")


class LiveSessionSummary(LiveStatus):
    """The researcher's row: the status plus how the session was made and whether a worker runs it."""

    seed: int
    label: str | None
    created_at: str
    updated_at: str
    events: int
    driven: bool = Field(description="A worker holds the session's lease now.")


class Lateness(BaseModel):
    p50: float
    p99: float
    max: float


class LiveStats(BaseModel):
    """One worker's live runner since its last reset (the benchmark's source)."""

    worker: str = Field(description="host:pid:nonce of the answering worker process.")
    sessions: int = Field(description="Sessions it drives now.")
    seconds: float
    ticks: int
    skipped: int = Field(description="Ticks skipped because the clock fell more than five behind.")
    frames: int
    dropped: int = Field(description="Frames replaced before they were sent (a slow page).")
    bytes: int = Field(description="Payload characters sent (the socket is not compressed: these are the bytes on the wire, less framing).")
    cpu_seconds: float = Field(description="The worker process's CPU time.")
    lateness_ms: Lateness = Field(description="How late ticks ran after their deadline.")
