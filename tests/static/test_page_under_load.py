"""The participant's page against a busy server, its security policy, and /docs, in Chromium."""

from __future__ import annotations

import time

import pytest

from tests.static.test_study_page import (answer_everything, browser, exported, new_page, page, saved_participant,  # noqa: F401
                                          shot, site, start)

pytestmark = [pytest.mark.browser, pytest.mark.slow]
CSP_WATCH = ("window.__csp = []; document.addEventListener('securitypolicyviolation', "
             "(e) => window.__csp.push(`${e.violatedDirective} ${e.blockedURI}`));")


def test_one_request_per_answer_and_a_503_is_waited_out(site, page):
    requests, posts_at = [], []
    page.on("request", lambda r: requests.append((r.method, r.url.rsplit("/", 1)[-1])))

    def busy_once(route):
        posts_at.append(time.monotonic())
        if len(posts_at) == 1:  # the server is overloaded for the first answer
            route.fulfill(status=503, headers={"Retry-After": "1"}, content_type="application/json",
                          body='{"detail": "server busy: retry after Retry-After seconds"}')
        else:
            route.continue_()

    page.route("**/responses", busy_once)
    page.goto(f"{site.url}/study/")
    start(page)
    answer_everything(page)
    rows = exported(site, "responses", saved_participant(page))
    assert requests.count(("POST", "responses")) == len(rows) + 1  # each answer once, the refused one twice
    assert requests.count(("GET", "trial")) <= 2  # the first trial, and again after the prior screen
    assert posts_at[1] - posts_at[0] >= 1.0  # it waited the Retry-After it was given
    assert [int(r["trial_index"]) for r in rows] == list(range(len(rows)))


def test_the_page_runs_under_its_own_security_policy(site, new_page):
    page = new_page(bypass_csp=False)  # so only clicks and selectors below: no evaluated strings
    page.add_init_script(CSP_WATCH)
    page.goto(f"{site.url}/study/")
    start(page)
    for _ in range(3):  # the practice moves, then the prior screen, then a training move
        page.wait_for_selector("body[data-awaiting='answer']", state="attached")
        page.click("#submit")
    page.click("#screen-prior [data-next]")
    page.wait_for_selector("body[data-awaiting='answer']", state="attached")
    page.click("#submit")
    page.wait_for_selector("body[data-awaiting='answer']", state="attached")
    assert page.evaluate("window.__csp") == []  # nothing the page does is blocked by its policy
    assert len(exported(site, "responses", saved_participant(page))) == 4


def test_docs_render_from_this_origin_only(site, page):
    seen, errors = [], []
    page.on("request", lambda r: seen.append(r.url))
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.goto(f"{site.url}/docs")
    page.wait_for_selector(".swagger-ui .title")
    page.wait_for_selector(".opblock-summary-path")
    assert "CoachLab" in page.inner_text(".swagger-ui .title")
    assert page.locator(".opblock").count() >= 7
    shot(page, "docs")
    assert all(url.startswith(site.url) for url in seen), [u for u in seen if not u.startswith(site.url)]
    assert errors == []
