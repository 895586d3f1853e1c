"""A study server with a short robot protocol (seconds, not minutes), on both backends."""

from __future__ import annotations

import json

import httpx
import pytest

from server.config import Settings
from tests.conftest import ADMIN_TOKEN, LiveServer, empty_database

SHORT = {"budget_seconds": 5, "practice_seconds": 1, "test_episodes": 2, "probe_episodes": 1, "curve_every": 2.5,
         "playback_speed": 8}
"""A robot protocol a test can take to the end in a minute."""


@pytest.fixture(scope="module", params=["sqlite", "postgresql"])
def robot_server(request, tmp_path_factory):
    folder = tmp_path_factory.mktemp("robot")
    protocol = folder / "robot.json"
    protocol.write_text(json.dumps(SHORT))
    database = empty_database(request, folder)
    url = next(database)
    with LiveServer(Settings(database_url=url, admin_token=ADMIN_TOKEN, robot_protocol_file=protocol)) as server:
        yield server
    next(database, None)


@pytest.fixture
def robot_api(robot_server):
    with httpx.Client(base_url=robot_server.url, timeout=60) as client:
        yield client
