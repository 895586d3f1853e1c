"""A study server with a short robot protocol (seconds, not minutes), on both backends."""

from __future__ import annotations

import json
from pathlib import Path

import httpx
import pytest

from server.core.config import Settings
from tests.conftest import ADMIN_TOKEN, LiveServer, empty_database

SHORT = {"budget_seconds": 5, "practice_seconds": 1, "test_episodes": 2, "probe_episodes": 1, "curve_every": 2.5,
         "playback_speed": 8}
"""A robot protocol a test can take to the end in a minute."""


def short_robot_server(folder: Path, database_url: str, **protocol) -> LiveServer:
    """A LiveServer (not started) whose robot protocol is SHORT with `protocol`'s changes, written in `folder`."""
    path = folder / "robot.json"
    path.write_text(json.dumps({**SHORT, **protocol}))
    return LiveServer(Settings(database_url=database_url, admin_token=ADMIN_TOKEN, robot_protocol_file=path))


@pytest.fixture(scope="module", params=["sqlite", "postgresql"])
def robot_server(request, tmp_path_factory):
    folder = tmp_path_factory.mktemp("robot")
    database = empty_database(request, folder)
    with short_robot_server(folder, next(database)) as server:
        yield server
    next(database, None)


@pytest.fixture
def robot_api(robot_server):
    with httpx.Client(base_url=robot_server.url, timeout=60) as client:
        yield client
