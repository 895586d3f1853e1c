"""SIGKILL while studies are being opened, paused and closed: each is left in the old status or the new, whole
(its times agree with its status), and the restarted server serves it so (a real `coachlab serve`)."""

from __future__ import annotations

import signal
import threading
from concurrent.futures import ThreadPoolExecutor

import httpx
import pytest

from tests.conftest import free_port
from tests.factories import bearer
from tests.server.test_serve_crash import CRASH_ADMIN, start_server

pytestmark = pytest.mark.slow
STUDIES = 12
STEPS = (("draft", "open"), ("open", "paused"), ("paused", "closed"))


def whole(study: dict) -> bool:
    """The status and the times agree: opened once it was ever open, a closing time exactly when closed."""
    ever_open = study["status"] != "draft"
    return (study["opened_at"] is not None) == ever_open and (study["closed_at"] is not None) == (
        study["status"] == "closed")


def test_sigkill_during_status_changes_leaves_each_study_in_one_state(fresh_database_url, tmp_path):
    port, log, admin = free_port(), tmp_path / "serve.log", bearer(CRASH_ADMIN)
    url = f"http://127.0.0.1:{port}"
    server = start_server(fresh_database_url, port, log)
    try:
        slugs = [f"s{i}" for i in range(STUDIES)]
        for slug in slugs:
            assert httpx.post(f"{url}/api/admin/studies", json={"slug": slug, "kind": "dog"}, headers=admin,
                              timeout=30).status_code == 201
        for before, after in STEPS:
            acked: set[str] = set()
            first = threading.Event()

            def change(slug: str) -> None:
                try:
                    r = httpx.patch(f"{url}/api/admin/studies/{slug}", json={"status": after}, headers=admin,
                                    timeout=10)
                except httpx.TransportError:
                    return
                if r.status_code == 200:
                    acked.add(slug)
                    first.set()

            with ThreadPoolExecutor(6) as pool:
                for slug in slugs:
                    pool.submit(change, slug)
                first.wait(30)
                server.send_signal(signal.SIGKILL)  # mid-way: some changed and acknowledged, some not yet
            server.wait(10)
            server = start_server(fresh_database_url, port, log)
            studies = {s["slug"]: s for s in httpx.get(f"{url}/api/admin/studies", headers=admin, timeout=30).json()}
            for slug in slugs:
                study = studies[slug]
                assert study["status"] in (before, after) and whole(study), study
                if slug in acked:
                    assert study["status"] == after, slug  # an acknowledged change survived
            for slug in slugs:  # finish the step, so the next one starts from one status
                if studies[slug]["status"] == before:
                    assert httpx.patch(f"{url}/api/admin/studies/{slug}", json={"status": after}, headers=admin,
                                       timeout=30).status_code == 200
    finally:
        server.kill()
        server.wait(10)
