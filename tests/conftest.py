"""Shared fixtures: the two database backends, a real uvicorn server, and helpers.

PostgreSQL tests run against the server on 127.0.0.1:5432 (database `test`, trust auth),
each pytest worker in a database of its own. Where no server answers they skip with a
reason, except in CI (`CI` set), where that is a failure. The same goes for Chromium.
"""

from __future__ import annotations

import functools
import os
import secrets
import shutil
import socket
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
import uvicorn
from sqlalchemy import create_engine, text

from server.core.app import create_app
from server.core.config import Settings
from server.core.serving import ServerConfig

ROOT = Path(__file__).resolve().parent.parent
PG_SERVER = "postgresql+psycopg://postgres@127.0.0.1:5432"
ADMIN_TOKEN = "test-admin-token-0123456789abcdef"
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--no-first-run"]


def _share_one_tls_context() -> None:
    """Every httpx client the tests make shares one default TLS context.

    Making a client builds a context from certifi's bundle, which costs more than the plain-HTTP
    request it is made for, and the tests make thousands (each `httpx.get` in a polling loop,
    a client per simulated participant). The servers are plain HTTP, so nothing else changes."""
    from httpx._transports import default

    made = default.create_ssl_context
    shared = functools.cache(lambda: made())

    def create_ssl_context(verify=True, cert=None, trust_env=True):
        return shared() if (verify, cert, trust_env) == (True, None, True) else made(verify, cert, trust_env)

    default.create_ssl_context = create_ssl_context


_share_one_tls_context()

os.environ.setdefault("COACHLAB_PREPARE_REPLAYS", "false")
"""The servers the tests start (in-process and `coachlab serve`) do not make released sessions' replay
timelines in the background unless a test asks for it (Settings(prepare_replays=True)): each would start a
replays' process of its own for sessions nobody replays. tests/server/console/test_timeline.py and the
console's pages run with it on."""


def unavailable(reason: str) -> None:
    """Skip on a laptop that lacks a service; fail in CI, where nothing may skip."""
    if os.environ.get("CI"):
        pytest.fail(f"{reason} (CI is set, so this is an error)")
    pytest.skip(reason)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def postgres_server() -> str:
    try:
        engine = create_engine(f"{PG_SERVER}/test", connect_args={"connect_timeout": 3})
        with engine.connect() as conn:
            conn.execute(text("SELECT 1"))
        engine.dispose()
    except Exception as exc:
        unavailable(f"no PostgreSQL server answers on 127.0.0.1:5432 ({type(exc).__name__})")
    return PG_SERVER


def fresh_postgres_database(server: str) -> tuple[str, callable]:
    name = f"coachlab_test_{secrets.token_hex(4)}"
    admin = create_engine(f"{server}/test", isolation_level="AUTOCOMMIT")
    with admin.connect() as conn:
        conn.execute(text(f'CREATE DATABASE "{name}"'))

    def drop() -> None:
        with admin.connect() as conn:
            conn.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
        admin.dispose()

    return f"{server}/{name}", drop


def empty_database(request, folder) -> Iterator[str]:
    """A new, empty database of the backend `request.param` names."""
    if request.param == "sqlite":
        yield f"sqlite:///{folder / 'study.db'}"
        return
    url, drop = fresh_postgres_database(request.getfixturevalue("postgres_server"))
    yield url
    drop()


@pytest.fixture(scope="session", params=["sqlite", "postgresql"])
def database_url(request, tmp_path_factory) -> Iterator[str]:
    """One database of each backend for the whole session (one per pytest worker)."""
    yield from empty_database(request, tmp_path_factory.mktemp("db"))


@pytest.fixture(params=["sqlite", "postgresql"])
def fresh_database_url(request, tmp_path) -> Iterator[str]:
    """A database of each backend for this test alone."""
    yield from empty_database(request, tmp_path)


class LiveServer:
    """create_app() under a real uvicorn (configured as `coachlab serve` does) on a free port, in a background thread."""

    def __init__(self, settings: Settings, host: str = "127.0.0.1"):
        self.settings = settings
        self.port = free_port()
        self.url = f"http://{host}:{self.port}"
        self.app = create_app(settings)
        config = ServerConfig(self.app, host=host, port=self.port, log_level="warning",
                              header_timeout=settings.header_timeout_s)
        self.server = uvicorn.Server(config)
        self.thread = threading.Thread(target=self.server.run, daemon=True)

    def __enter__(self) -> LiveServer:
        self.thread.start()
        deadline = time.monotonic() + 20
        while not self.server.started:
            if time.monotonic() > deadline or not self.thread.is_alive():
                raise RuntimeError("uvicorn did not start")
            time.sleep(0.02)
        return self

    def __exit__(self, *exc) -> None:
        self.server.should_exit = True
        self.thread.join(timeout=10)


@pytest.fixture(scope="session")
def live_server(database_url) -> Iterator[LiveServer]:
    with LiveServer(Settings(database_url=database_url, admin_token=ADMIN_TOKEN)) as server:
        yield server


def wipe(database_url: str) -> None:
    engine = create_engine(database_url)
    with engine.begin() as conn:
        conn.execute(text("DELETE FROM robot_test_episodes"))
        conn.execute(text("DELETE FROM robot_runs"))
        conn.execute(text("DELETE FROM form_answers"))
        conn.execute(text("DELETE FROM responses"))
        conn.execute(text("DELETE FROM participants"))
        conn.execute(text("DELETE FROM audit_log"))
        conn.execute(text("DELETE FROM collaborator_tokens"))
        conn.execute(text("DELETE FROM studies WHERE slug NOT IN ('dog', 'robot')"))
        conn.execute(text("UPDATE studies SET status = 'open', closed_at = NULL"))
    engine.dispose()


@pytest.fixture
def api(live_server) -> Iterator[httpx.Client]:
    """An httpx client on an emptied study database (both backends)."""
    wipe(live_server.settings.database_url)
    live_server.app.state.studies.reset()
    with httpx.Client(base_url=live_server.url, timeout=30) as client:
        yield client


@pytest.fixture
def admin() -> dict[str, str]:
    return {"Authorization": f"Bearer {ADMIN_TOKEN}"}


@pytest.fixture(scope="session")
def chromium() -> str:
    if not shutil.which(CHROMIUM):
        unavailable(f"Chromium is not installed at {CHROMIUM} (apt-get install -y chromium)")
    return CHROMIUM
