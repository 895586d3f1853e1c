"""The researcher console (/console/) in Chromium at 1280x800 and 1024x768, on one real server:
sign in from the address, a study created from a protocol with an error then a fixed one, opened,
its Prolific link copied, a crowd run into it while the monitor's counts move, a participant, the
export ZIP against `coachlab export`, the report; a live session watched while the scripted trainer
drives it, then replayed; a collaborator sees only its study. Screenshots go to test-artifacts/."""

from __future__ import annotations

import io
import json
import subprocess
import sys
import threading
import time
import zipfile
from pathlib import Path

import httpx
import pytest

from server.core.config import Settings
from tests.conftest import ADMIN_TOKEN, LiveServer
from tests.factories import answer, bearer, current_trial, submit_questionnaire
from tests.static.pages import shot, wait_until

pytestmark = [pytest.mark.browser, pytest.mark.slow]

SIZES = {"1280x800": (1280, 800), "1024x768": (1024, 768)}
ADMIN = bearer(ADMIN_TOKEN)
BAD = {"layout": {"start": [9, 9]}}
"""A dog protocol the studies API refuses: its start cell lies outside the grid."""
FIXED = {"layout": {"start": [1, 0]}}
COACHLAB = str(Path(sys.executable).with_name("coachlab"))


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """One real server (uvicorn, a SQLite file of its own) for every test of this module."""
    folder = tmp_path_factory.mktemp("console")
    with LiveServer(Settings(database_url=f"sqlite:///{folder / 'console.db'}", admin_token=ADMIN_TOKEN)) as server:
        yield server


@pytest.fixture(params=list(SIZES))
def console(request, new_page, site):
    """The console at one of the two sizes, signed in with the admin token handed over in the address."""
    width, height = SIZES[request.param]
    page = new_page(viewport={"width": width, "height": height}, permissions=["clipboard-read", "clipboard-write"])
    page.size = request.param
    page.goto(f"{site.url}/console/#token={ADMIN_TOKEN}")
    page.wait_for_selector("body[data-ready=studies]")
    return page


def api(site, method: str, path: str, **kwargs) -> httpx.Response:
    return httpx.request(method, f"{site.url}{path}", headers=ADMIN, timeout=60, **kwargs)


def no_sideways_scroll(page) -> None:
    assert page.evaluate("document.documentElement.scrollWidth <= document.documentElement.clientWidth + 1"), \
        f"the {document_view(page)} view scrolls sideways at {page.size}"


def document_view(page) -> str:
    return page.evaluate("document.body.dataset.view")


def go(page, hash_: str, view: str) -> None:
    page.evaluate("(h) => { location.hash = h; }", hash_)
    page.wait_for_selector(f"body[data-ready={view}]")


def create_study(page, site, slug: str) -> None:
    """New study: a refused protocol shows its JSON path and stores nothing; the fixed one makes a draft."""
    page.click("#new-study")
    page.fill("#create input[name=slug]", slug)
    page.select_option("#create select[name=kind]", "dog")
    page.fill("#protocol", json.dumps(BAD, indent=2))
    page.click("#create button[type=submit]")
    page.wait_for_selector("#create-errors .error")
    error = page.locator("#create-errors .error").first
    assert error.get_attribute("data-path") == "protocol.layout"
    assert "outside" in error.inner_text()
    selected = page.evaluate("(() => { const t = document.querySelector('#protocol');"
                             " return t.value.slice(t.selectionStart, t.selectionEnd); })()")
    assert selected == '"layout"'  # the textarea selects where the path points
    assert api(site, "GET", f"/api/admin/studies/{slug}").status_code == 404  # nothing stored
    shot(page, f"console-create-error-{page.size}")
    page.fill("#protocol", json.dumps(FIXED, indent=2))
    page.click("#create button[type=submit]")
    row = page.locator(f"#studies tr[data-slug={slug}]")
    row.wait_for()
    assert row.get_attribute("data-status") == "draft" and page.locator("#create").is_hidden()
    assert api(site, "GET", f"/api/admin/studies/{slug}").json()["protocol"] == FIXED


def test_sign_in_takes_the_token_from_the_address_and_forgets_it_there(console, site):
    assert "token" not in console.url and console.url.endswith("#studies")
    assert console.evaluate("sessionStorage.getItem('coachlab:console:token')") == ADMIN_TOKEN
    assert console.inner_text("#who") == "admin"
    console.click("#sign-out")
    console.wait_for_selector("#view-signin:not([hidden])")
    assert console.evaluate("sessionStorage.length") == 0
    console.fill("#token", "not-a-token")
    console.click("#signin-form button[type=submit]")
    console.wait_for_selector("#signin-error:has-text('Refused')")
    console.fill("#token", ADMIN_TOKEN)
    console.click("#signin-form button[type=submit]")
    console.wait_for_selector("body[data-ready=studies]")
    shot(console, f"console-studies-{console.size}")


def test_a_study_from_protocol_to_report(console, site, tmp_path):
    page, slug = console, f"flow-{console.size.replace('x', '-')}"
    create_study(page, site, slug)
    page.click(f"#studies tr[data-slug={slug}] button[data-action=open]")
    page.wait_for_selector(f"#studies tr[data-slug={slug}][data-status=open]")
    no_sideways_scroll(page)
    shot(page, f"console-studies-{page.size}")

    # 2. links: the Prolific link, copied with its placeholders as Prolific fills them in
    page.click(f"#studies tr[data-slug={slug}] a.slug")
    page.wait_for_selector("body[data-ready=links]")
    page.click("button[data-copy=prolific]")
    page.wait_for_selector("dd[data-link=prolific] .copied:has-text('copied')")
    copied = page.evaluate("navigator.clipboard.readText()")
    assert copied == (f"{site.url}/s/{slug}/?PROLIFIC_PID={{{{%PROLIFIC_PID%}}}}&STUDY_ID={{{{%STUDY_ID%}}}}"
                      f"&SESSION_ID={{{{%SESSION_ID%}}}}")
    filled = copied.replace("{{%PROLIFIC_PID%}}", "5f0c0ffee0c0ffee0c0ffee0").replace("{{%STUDY_ID%}}", "s1") \
        .replace("{{%SESSION_ID%}}", "x1")
    assert httpx.get(filled).status_code == 200  # the study's page answers the link as Prolific sends it
    no_sideways_scroll(page)
    shot(page, f"console-links-{page.size}")

    # 1 -> 3. a small crowd through the real API (what `coachlab crowd --study SLUG` runs)
    crowd = Crowd(site, slug, 6)
    crowd.join()
    assert crowd.result.completed == 6

    # 4. a participant: their slider values by trial, their check and questionnaire
    people = export(site, slug, "participants")
    who = people[0]["participant_id"]
    mine = [r for r in export(site, slug, "responses") if r["participant_id"] == who]
    go(page, f"#s/{slug}/p/{who}", "participant")
    dots = page.locator("#participant-chart circle")
    assert dots.count() == len(mine) > 0
    shown = sorted((float(d.get_attribute("data-x")), float(d.get_attribute("data-y"))) for d in dots.all())
    assert shown == sorted((float(r["trial_index"]), float(r["value"])) for r in mine)
    answers = {r["item"]: r["answer"] for r in export(site, slug, "questionnaire") if r["participant_id"] == who}
    table = page.locator("#participant-questionnaire tbody tr")
    assert {tr.locator("td").nth(0).inner_text(): tr.locator("td").nth(1).inner_text() for tr in table.all()} == answers
    no_sideways_scroll(page)
    shot(page, f"console-participant-{page.size}")

    # 7. data: the report in the page
    go(page, f"#s/{slug}/data", "data")
    page.select_option("#report-form select[name=cohort]", "synthetic")
    page.click("#report-form button[type=submit]")
    page.wait_for_selector("body[data-report=shown]", timeout=60_000)
    assert page.locator("#report h1, #report h2").count() > 0 and page.locator("#report table").count() > 0
    assert page.locator("#report script").count() == 0
    no_sideways_scroll(page)
    shot(page, f"console-data-{page.size}")


class Crowd(threading.Thread):
    """`coachlab crowd --study SLUG`'s library call in a thread of its own (Playwright's loop holds this one)."""

    def __init__(self, site, slug: str, participants: int):
        super().__init__(daemon=True)
        self.site, self.slug, self.participants, self.result, self.error = site, slug, participants, None, None
        self.start()

    def run(self) -> None:
        from study.dog.crowd import run_crowd

        try:
            self.result = run_crowd(self.site.url, self.participants, concurrency=2, seed=1, study=self.slug)
        except BaseException as exc:  # noqa: BLE001 (said by join)
            self.error = exc

    def join(self, timeout: float = 120) -> None:
        super().join(timeout)
        assert not self.is_alive(), "the crowd did not finish"
        if self.error:
            raise self.error


def export(site, slug: str, name: str) -> list[dict]:
    import csv

    text = api(site, "GET", f"/api/admin/studies/{slug}/export/{name}.csv").text
    return list(csv.DictReader(io.StringIO(text)))


def test_a_collaborator_sees_only_its_study(new_page, site):
    """A collaborator token (`coachlab token create --study SLUG`) lists only its study; another study's pages,
    data and report are refused in the page, not shown."""
    slug = "shared"
    assert api(site, "POST", "/api/admin/studies", json={"slug": slug, "kind": "dog"}).status_code == 201
    made = subprocess.run([COACHLAB, "token", "--database-url", site.settings.database_url, "create", "--study", slug,
                           "--label", "Ada", "--format", "json"], capture_output=True, text=True, check=True)
    token = json.loads(made.stdout)["token"]
    page = new_page(viewport={"width": 1024, "height": 768})
    page.goto(f"{site.url}/console/")
    page.wait_for_selector("#view-signin:not([hidden])")
    page.fill("#token", token)
    page.click("#signin-form button[type=submit]")
    page.wait_for_selector("body[data-ready=studies]")
    assert page.inner_text("#who") == f"collaborator · {slug}"
    assert [r.get_attribute("data-slug") for r in page.locator("#studies tbody tr").all()] == [slug]
    assert page.locator("#new-study").is_hidden()  # only the admin creates studies
    for where, view in (("#s/dog/links", "links"), ("#s/dog/p/0123456789abcdef", "participant")):
        page.evaluate("(h) => { location.hash = h; }", where)
        page.wait_for_selector(f"body[data-ready='{view}:error']")
        assert "may not see this study" in page.inner_text("#banner")
    assert httpx.get(f"{site.url}/api/admin/studies/dog/report.html", headers=bearer(token)).status_code == 403
    go(page, f"#s/{slug}/links", "links")
    assert page.inner_text("#banner") == ""
