"""A crowd at once against a real `coachlab serve` process, on SQLite and PostgreSQL.

Before the fix every request held a database lock across threadpool hops, so past about
40 requests in flight the server stopped (500s and 30 s stalls); these tests send more
than that at the same instant and expect every answer to be a success.
"""

from __future__ import annotations

import json
import signal
import threading
from concurrent.futures import ThreadPoolExecutor

import httpx
import pytest

from study.dog.crowd import run_crowd
from tests.conftest import free_port
from tests.factories import bearer
from tests.server.test_serve_crash import CRASH_ADMIN as ADMIN
from tests.server.test_serve_crash import start_server

pytestmark = pytest.mark.slow
CONDITIONS = ("improving", "steady", "degrading")
# Three conditions of one short episode each: every participant is still in flight at once,
# with five answers to give instead of the default protocol's 24 (the load is the concurrency).
SHORT_PROTOCOL = {
    "layout": {"width": 4, "height": 2, "start": [0, 0], "goal": [3, 0], "green": [[1, 0], [2, 0]]},
    "behaviours": {"bad": ["right"] * 3, "good": ["up", "right", "right", "right", "down"],
                   "alright": ["up", "right", "right", "right", "down"]},
    "tutorial": ["up"],
    "conditions": {name: {"prior_label": prior, "episodes": ["alright"]}
                   for name, prior in zip(CONDITIONS, ("bad", "alright", "good"))},
}


@pytest.fixture(scope="module", params=["sqlite", "postgresql"])
def serving(request, tmp_path_factory):
    """A `coachlab serve` process on a fresh database of each backend, shared by this module."""
    folder = tmp_path_factory.mktemp("load")
    if request.param == "sqlite":
        url, drop = f"sqlite:///{folder / 'load.db'}", lambda: None
    else:
        from tests.conftest import fresh_postgres_database
        url, drop = fresh_postgres_database(request.getfixturevalue("postgres_server"))
    protocol = folder / "protocol.json"
    protocol.write_text(json.dumps(SHORT_PROTOCOL))
    port = free_port()
    proc = start_server(url, port, folder / "serve.log", extra=["--protocol", str(protocol)])
    yield f"http://127.0.0.1:{port}"
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=30)
    drop()


def at_once(url: str, n: int, request) -> list[httpx.Response]:
    """`request(client, i)` from n threads released together by a barrier, each on a connection
    opened beforehand, so all n requests are in flight at the same moment.

    The clients are made first (making one is slow on a loaded machine), so the connections
    sit idle only briefly: uvicorn closes a keep-alive connection idle for 5 s. One that was
    closed that way anyway (the request never reached the server) is sent again."""
    barrier = threading.Barrier(n)
    clients = [httpx.Client(base_url=url, timeout=60) for _ in range(n)]

    def one(i: int) -> httpx.Response:
        client = clients[i]
        client.get("/api/study")  # connect now, not after the barrier
        barrier.wait(timeout=60)
        try:
            return request(client, i)
        except httpx.RemoteProtocolError:
            return request(client, i)

    try:
        with ThreadPoolExecutor(n) as pool:
            return list(pool.map(one, range(n)))
    finally:
        for client in clients:
            client.close()


def test_sixty_simultaneous_registrations_split_twenty_each_ten_times(serving):
    for round_ in range(10):
        replies = at_once(serving, 60, lambda client, i: client.post(
            "/api/participants", json={"platform": "prolific", "worker_id": f"r{round_}p{i}",
                                       "study_id": "S", "session_id": f"s{i}"}))
        assert [r.status_code for r in replies] == [201] * 60, {r.status_code: r.text for r in replies}
        conditions = [r.json()["condition"] for r in replies]
        assert {c: conditions.count(c) for c in CONDITIONS} == dict.fromkeys(CONDITIONS, 20), f"round {round_}"
    summary = httpx.get(f"{serving}/api/admin/summary", headers=bearer(ADMIN)).json()["conditions"]
    assert {c: s["started"] for c, s in summary.items()} == dict.fromkeys(CONDITIONS, 200)


def test_the_same_answer_fifty_times_at_once_is_stored_once(serving):
    me = httpx.post(f"{serving}/api/participants", json={"platform": "direct"}).json()
    trial = httpx.get(f"{serving}/api/participants/{me['participant_id']}/trial", headers=bearer(me["token"])).json()
    replies = at_once(serving, 50, lambda client, i: client.post(
        f"/api/participants/{me['participant_id']}/responses", headers=bearer(me["token"]),
        json={"episode": trial["episode"], "step": trial["step"], "value": 7.0}))
    assert sorted(r.status_code for r in replies) == [200] * 49 + [201]
    assert {r.json()["remaining"] for r in replies} == {trial["total"] - 1}
    rows = httpx.get(f"{serving}/api/admin/export/responses.csv", headers=bearer(ADMIN)).text.splitlines()
    assert sum(me["participant_id"] in row for row in rows) == 1


def test_a_hundred_participants_at_once_finish_without_a_server_error(serving):
    result = run_crowd(serving, 100, concurrency=100, seed=3)
    assert (result.completed, result.errors) == (100, ())
    assert max(result.by_condition.values()) - min(result.by_condition.values()) <= 1
