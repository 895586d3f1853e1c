"""Settings from `COACHLAB_*` environment variables (or arguments), read once per app."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Literal

from pydantic import Field, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

DEFAULT_DATABASE_URL = "sqlite:///data/coachlab.db"
MTURK_SUBMIT_HOSTS = ("https://www.mturk.com", "https://workersandbox.mturk.com")
ADMIN_TOKEN_MIN = 32
"""Shortest admin token accepted: it guards every participant's data."""


class Settings(BaseSettings):
    """Everything a deployment may change; defaults run a local study on SQLite."""

    model_config = SettingsConfigDict(env_prefix="COACHLAB_", extra="ignore")

    database_url: str = Field(DEFAULT_DATABASE_URL, description="Any SQLAlchemy URL; SQLite paths are relative to the working directory.")
    admin_token: str | None = Field(None, min_length=ADMIN_TOKEN_MIN,
                                    description="Bearer token for /api/admin (at least 32 characters); `serve` makes "
                                                "and stores one when unset.")
    protocol_file: Path | None = Field(None, description="A JSON protocol replacing the paper's dog study layout.")
    robot_protocol_file: Path | None = Field(None, description="A JSON robot-study protocol (docs/robot-study.md); "
                                                               "default: follow, COACH against TAMER, 3 minutes.")
    robot_workers: int = Field(1, ge=1, le=16, description="Processes per server worker that test robot-study "
                                                           "robots and measure their training curves.")
    active_minutes: float = Field(30.0, gt=0, description="A started, unfinished participant counts towards balance for this long.")
    prolific_completion_url: str | None = Field(None, description="Where Prolific participants are sent at the end (your study's completion link).")
    cohort: Literal["live", "pilot"] = Field("live", description="pilot: every participant this server registers is marked pilot.")
    data_dir: Path = Field(Path("data"), description="Where the generated admin token is kept for a non-SQLite database.")
    db_slots: int = Field(3, ge=1, le=64, description="Request transactions in flight per worker process "
                                                     "(the connection pool holds these and a few for background work). "
                                                     "A worker's threads share one interpreter lock: more threads "
                                                     "than this contend for it rather than work (docs/operations.md).")
    db_wait_s: float = Field(10.0, gt=0, le=60, description="How long a request may wait for its turn at the "
                                                             "database before it answers 503 with Retry-After.")
    header_timeout_s: float = Field(10.0, gt=0, le=300, description="A connection whose request headers take longer is closed.")
    prepare_replays: bool = Field(True, description="Make each released live session's replay timeline at once, in a "
                                  "background process of lower priority, so the console's replay opens with a read.")
    telemetry: bool = Field(False, description="FastAPI's native OpenTelemetry spans, metrics and logs (exported by an "
                            "OpenTelemetry SDK the environment configures). Off, a request skips FastAPI's look at "
                            "the global providers, which reads the environment three times per request.")
    live_max_sessions: int = Field(30, ge=1, le=1000, description="Live sessions one worker ticks at once; more connections are closed with 4503.")
    live_create: Literal["auto", "token", "admin", "open"] = Field(
        "auto", description="Who may create live sessions: auto (open on loopback, else a token), token (admin or a "
                            "participant's), admin, or open (docs/live.md).")

    @field_validator("admin_token", mode="before")
    @classmethod
    def _blank_is_unset(cls, value):
        return None if value == "" else value


@lru_cache
def get_settings() -> Settings:
    return Settings()
