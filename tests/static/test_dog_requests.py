"""What the dog page asks of the server, request by request, and the load benchmark asking the same.

The page's API requests are recorded in Chromium from consent to the completion code: one request per
answer (the answer's reply carries the next trial), GET .../trial only when the page starts showing
trials, after a reload, after the questionnaire and when another tab answered first. The load
benchmark's participant (tests/bench/bench_load.py, `participant_path`) is then run against the same
server and must send the same requests (method and path, in order), so that its figures describe the
page the product ships.
"""

from __future__ import annotations

import asyncio
import re
from concurrent.futures import ThreadPoolExecutor
from itertools import groupby
from urllib.parse import urlsplit

import httpx
import pytest

from tests.bench import bench_load
from tests.conftest import ADMIN_TOKEN
from tests.static.pages import (
    answer_everything,
    exported,
    saved_participant,
    start,
    wait_for_turn,
    wait_until,
)

pytestmark = [pytest.mark.browser, pytest.mark.slow]

ID = re.compile(r"(?<=/api/participants/)[0-9a-f]{16}(?=/|$)")
TRIAL, ANSWER = "GET /api/participants/{id}/trial", "POST /api/participants/{id}/responses"


def shape(method: str, url: str) -> str:
    """"POST /api/participants/{id}/responses": the request with the participant's id taken out."""
    return f"{method} {ID.sub('{id}', urlsplit(url).path)}"


def runs(requests: list[str]) -> list[tuple[str, int]]:
    """Consecutive repeats counted: [("GET /api/study", 1), (ANSWER, 23), ...]."""
    return [(r, len(list(group))) for r, group in groupby(requests)]


def recorder(page) -> list[str]:
    seen: list[str] = []
    page.on("request", lambda r: seen.append(shape(r.method, r.url)) if "/api/" in r.url else None)
    return seen


WHOLE_STUDY = ["GET /api/study", "POST /api/participants", "POST /api/participants/{id}/comprehension", TRIAL, ANSWER,
               "POST /api/participants/{id}/questionnaire", TRIAL]
"""The page's requests through a whole study (a direct link, no reload), repeats counted once."""


def test_the_page_sends_one_request_per_answer_and_the_load_benchmark_sends_the_same(site, page):
    seen = recorder(page)
    page.goto(f"{site.url}/study/")
    start(page)
    answer_everything(page)
    answers = len(exported(site, "responses", saved_participant(page)))
    assert runs(seen) == [(r, answers if r == ANSWER else 1) for r in WHOLE_STUDY]

    sent: list[tuple[str, str]] = []
    tally = bench_load.Tally()

    async def one() -> bool:
        conn = bench_load.Connection(site.port, log=sent)
        try:
            return await bench_load.participant_path(conn, tally)
        finally:
            conn.close()

    with ThreadPoolExecutor(1) as thread:  # Playwright's own event loop runs in this one
        assert thread.submit(lambda: asyncio.run(one())).result() and not tally.errors, tally.errors
    bench = [shape(method, path) for method, path in sent]
    (benched,) = {ID.search(path).group() for _, path in sent if ID.search(path)}
    assert runs(bench) == [(r, len(exported(site, "responses", benched)) if r == ANSWER else 1) for r in WHOLE_STUDY]
    assert [r for r, _ in runs(bench)] == [r for r, _ in runs(seen)]  # the same requests, whatever the condition


def test_a_studys_own_link_sends_the_same_requests_as_the_load_benchmarks_participants_of_it(site, page):
    """The bench's many-studies rows (`--studies 20`) drive participants by /s/{slug}/: the page of such a study,
    recorded in Chromium, and the bench's participant with `slug` send the same requests in the same order."""
    admin = {"Authorization": f"Bearer {ADMIN_TOKEN}"}
    with httpx.Client(base_url=site.url, headers=admin, timeout=30) as api:
        assert api.post("/api/admin/studies", json={"slug": "second", "kind": "dog"}).status_code == 201
        assert api.patch("/api/admin/studies/second", json={"status": "open"}).status_code == 200
    own = ["GET /api/studies/second", "POST /api/studies/second/participants", *WHOLE_STUDY[2:]]
    seen = recorder(page)
    page.goto(f"{site.url}/s/second/")
    start(page)
    answer_everything(page)
    assert [r for r, _ in runs(seen)] == own

    sent: list[tuple[str, str]] = []
    tally = bench_load.Tally()

    async def one() -> bool:
        conn = bench_load.Connection(site.port, log=sent)
        try:
            return await bench_load.participant_path(conn, tally, slug="second")
        finally:
            conn.close()

    with ThreadPoolExecutor(1) as thread:
        assert thread.submit(lambda: asyncio.run(one())).result() and not tally.errors, tally.errors
    assert [r for r, _ in runs([shape(method, path) for method, path in sent])] == own


def test_a_reload_asks_for_the_trial_once_and_a_lost_reply_is_retried_without_asking(site, page):
    seen = recorder(page)
    page.goto(f"{site.url}/study/")
    start(page)
    assert wait_for_turn(page) == "answer"
    page.keyboard.press("Enter")
    wait_until(page, "document.querySelector('#progress').textContent.startsWith('2 /')")
    assert wait_for_turn(page) == "answer"
    title = page.inner_text("#trial-title")
    del seen[:]
    page.reload()
    assert wait_for_turn(page) == "answer" and page.inner_text("#trial-title") == title
    assert seen == ["GET /api/study", TRIAL]

    lost: list[int] = []

    def lose_first_reply(route):  # the server stores the answer; its reply never reaches the page
        if not lost:
            lost.append(route.fetch().status)
            route.abort("connectionreset")
        else:
            route.continue_()

    page.route("**/responses", lose_first_reply)
    del seen[:]
    page.keyboard.press("Enter")
    wait_until(page, "document.body.dataset.awaiting === 'answer' && "
                     f"document.querySelector('#trial-title').textContent !== {title!r}")
    assert lost == [201] and seen == [ANSWER, ANSWER]  # the retry's 200 carried the next trial
    rows = exported(site, "responses", saved_participant(page))
    assert len(rows) == 2 and len({(r["episode"], r["step"]) for r in rows}) == 2


def test_an_answer_another_tab_gave_first_is_followed_by_asking_the_server(site, page):
    seen = recorder(page)
    page.goto(f"{site.url}/study/")
    start(page)
    assert wait_for_turn(page) == "answer"
    other = page.context.new_page()  # the same participant in a second tab
    other.goto(f"{site.url}/study/")
    assert wait_for_turn(other) == "answer"
    other.keyboard.press("End")
    other.keyboard.press("Enter")
    assert wait_for_turn(other) == "answer"
    del seen[:]
    page.keyboard.press("Enter")  # 409: this trial has another answer already; the page asks what is current
    wait_until(page, f"document.body.dataset.awaiting === 'answer' && "
                     f"document.querySelector('#trial-title').textContent === {other.inner_text('#trial-title')!r}")
    assert seen == [ANSWER, TRIAL]
    (first,) = exported(site, "responses", saved_participant(page))[:1]
    assert float(first["value"]) == 50.0
