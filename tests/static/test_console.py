"""The researcher console (/console/) in Chromium at 1280x800 and 1024x768, on one real server:
sign in from the address, a study created from a protocol with an error then a fixed one, opened,
its Prolific link copied, a crowd run into it while the monitor's counts move, a participant, the
export ZIP against `coachlab export`, the report; a live session watched while the scripted trainer
drives it, then replayed; a collaborator sees only its study. Screenshots go to test-artifacts/."""

from __future__ import annotations

import csv
import io
import json
import os
import re
import subprocess
import sys
import threading
import time
import zipfile
from html import unescape
from pathlib import Path

import httpx
import pytest

from server.core.config import Settings
from tests.conftest import ADMIN_TOKEN, LiveServer
from study.agents.realtime_coach import RealtimeCoachConfig
from study.robot.turtlebot import ACTIONS
from tests.factories import (answer, bearer, current_trial, offline_session, settled, stored_timeline,
                             submit_questionnaire)
from tests.static.pages import shot, wait_until

pytestmark = [pytest.mark.browser, pytest.mark.slow]

SIZES = {"1280x800": (1280, 800), "1024x768": (1024, 768)}
ADMIN = bearer(ADMIN_TOKEN)
BAD = {"layout": {"start": [9, 9]}}
"""A dog protocol the studies API refuses: its start cell lies outside the grid."""
FIXED = {"layout": {"start": [1, 0]}}
COACHLAB = str(Path(sys.executable).with_name("coachlab"))
MONITOR_ANSWERS = int(os.environ.get("CONSOLE_MONITOR_ANSWERS", "10"))
"""Answers whose way to the monitor is timed (and printed) per size; docs/console.md's figure takes 50."""


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """One real server (uvicorn, a SQLite file of its own) for every test of this module."""
    folder = tmp_path_factory.mktemp("console")
    with LiveServer(Settings(database_url=f"sqlite:///{folder / 'console.db'}", admin_token=ADMIN_TOKEN,
                             prepare_replays=True)) as server:
        yield server


def signed_in(new_page, site, size: str):
    """The console at `size`, signed in with the admin token handed over in the address (as `make run` prints it)."""
    width, height = SIZES[size]
    page = new_page(viewport={"width": width, "height": height}, permissions=["clipboard-read", "clipboard-write"])
    page.size = size
    page.goto(f"{site.url}/console/#token={ADMIN_TOKEN}")
    page.wait_for_selector("body[data-ready=studies]")
    return page


@pytest.fixture(params=list(SIZES))
def console(request, new_page, site):
    """The console at each of the two sizes, signed in."""
    return signed_in(new_page, site, request.param)


def api(site, method: str, path: str, **kwargs) -> httpx.Response:
    return httpx.request(method, f"{site.url}{path}", headers=ADMIN, timeout=60, **kwargs)


def no_sideways_scroll(page) -> None:
    assert page.evaluate("document.documentElement.scrollWidth <= document.documentElement.clientWidth + 1"), \
        f"the {document_view(page)} view scrolls sideways at {page.size}"


def document_view(page) -> str:
    return page.evaluate("document.body.dataset.view")


def go(page, hash_: str, view: str) -> None:
    page.evaluate("(h) => { location.hash = h; }", hash_)
    page.wait_for_selector(f"body[data-ready='{view}']")


def create_study(page, site, slug: str) -> None:
    """New study: a refused protocol (pasted) shows its JSON path and stores nothing; the fixed one (uploaded) makes
    a draft."""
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
    fixed = json.dumps(FIXED, indent=2)  # the fixed one uploaded as a file rather than pasted
    page.set_input_files("#protocol-file", files=[{"name": "protocol.json", "mimeType": "application/json",
                                                   "buffer": fixed.encode()}])
    wait_until(page, "(want) => document.querySelector('#protocol').value === want", fixed)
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
    no_sideways_scroll(console)
    shot(console, f"console-signin-{console.size}")
    console.fill("#token", ADMIN_TOKEN)
    console.click("#signin-form button[type=submit]")
    console.wait_for_selector("body[data-ready=studies]")
    shot(console, f"console-studies-{console.size}")


def test_a_study_from_protocol_to_report(console, site, tmp_path):
    page, slug = console, f"flow-{console.size.replace('x', '-')}"
    create_study(page, site, slug)
    page.click(f"#studies tr[data-slug={slug}] button[data-action=open]")
    page.wait_for_selector(f"#studies tr[data-slug={slug}][data-status=open]")
    page.click(f"#studies tr[data-slug={slug}] button[data-action=paused]")  # paused, then open again
    page.wait_for_selector(f"#studies tr[data-slug={slug}][data-status=paused]")
    page.click(f"#studies tr[data-slug={slug}] button[data-action=open]")
    page.wait_for_selector(f"#studies tr[data-slug={slug}][data-status=open]")
    page.click(f"#studies tr[data-slug={slug}] button[data-action=copy]")  # a new draft like it
    page.fill(f"#studies tr[data-slug={slug}] input[name=copy-slug]", f"{slug}-b")
    page.click(f"#studies tr[data-slug={slug}] form.copy button[type=submit]")
    page.wait_for_selector(f"#studies tr[data-slug={slug}-b][data-status=draft]")
    assert api(site, "GET", f"/api/admin/studies/{slug}-b").json()["protocol"] == FIXED
    page.click(f"#studies tr[data-slug={slug}-b] button[data-action=closed]")  # closing asks twice
    assert page.get_attribute(f"#studies tr[data-slug={slug}-b] button[data-action=closed]", "data-armed") == "yes"
    page.click(f"#studies tr[data-slug={slug}-b] button[data-action=closed]")
    page.wait_for_selector(f"#studies tr[data-slug={slug}-b][data-status=closed]")
    assert [r["action"] for r in api(site, "GET", f"/api/admin/studies/{slug}-b/audit").json()] == ["create", "close"]
    no_sideways_scroll(page)
    assert page.evaluate("(w => w.scrollWidth <= w.clientWidth + 1)(document.querySelector('#studies').parentElement)"), \
        f"the studies table scrolls sideways at {page.size}"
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
    go(page, f"#s/{slug}/monitor", "monitor")
    page.wait_for_selector("body[data-monitor=open]")
    page.evaluate("window.notReloaded = true")
    # in two halves, so that the page must show a state in between by itself (one crowd of six can finish
    # within one of the stream's polls on a quick machine)
    for half, seed in enumerate((1, 2), start=1):
        crowd = dog_crowd(site, slug, 3, seed=seed)
        crowd.join()
        assert crowd.result.completed == 3
        wait_until(page, f"document.querySelector('[data-number=completed] strong').textContent === '{3 * half}'")
    assert started(page) == 6 and page.evaluate("window.notReloaded")  # the counts moved by themselves
    no_sideways_scroll(page)
    shot(page, f"console-monitor-{page.size}")
    answer_to_monitor(page, site, slug, answers=MONITOR_ANSWERS)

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

    # 7. data: the ZIP the page downloads holds what `coachlab export --study SLUG` writes, plus the audit log
    go(page, f"#s/{slug}/data", "data")
    with page.expect_download() as downloading:
        page.click("#download")
    download = downloading.value
    assert download.suggested_filename == f"{slug}-export.zip"
    archive = zipfile.ZipFile(download.path())
    out = tmp_path / "export"
    subprocess.run([COACHLAB, "export", "--study", slug, "--out", str(out), "--database-url", site.settings.database_url],
                   capture_output=True, text=True, check=True)
    written = {f.name: f.read_bytes() for f in out.iterdir()}
    assert {"study.json", "participants.csv", "responses.csv"} <= set(written)
    assert sorted(archive.namelist()) == sorted([*written, "audit.csv"])
    assert {name: archive.read(name) for name in written} == written
    audit = list(csv.DictReader(io.StringIO(archive.read("audit.csv").decode())))
    assert [r["action"] for r in audit][:5] == ["create", "open", "pause", "open", "copy"]  # then the CSVs it read
    assert audit[-1]["action"] == "export" and '"zip": true' in audit[-1]["detail"]  # the ZIP itself, by the admin
    assert audit[-1]["actor"] == "admin"
    page.wait_for_selector(f"#download-state:has-text('downloaded {slug}-export.zip')")

    # 7. data: the report in the page
    page.select_option("#report-form select[name=cohort]", "synthetic")
    page.click("#report-form button[type=submit]")
    page.wait_for_selector("body[data-report=shown]", timeout=60_000)
    assert page.locator("#report h1, #report h2").count() > 0 and page.locator("#report table").count() > 0
    assert page.locator("#report script").count() == 0
    no_sideways_scroll(page)
    shot(page, f"console-data-{page.size}")
    if page.size == "1280x800":  # with the models (9 s more): the sections `coachlab report dog --models` writes
        # (its calibrating crowds left out: they change numbers, not sections)
        plain = page.locator("#report h2").all_inner_texts()
        page.check("#report-form input[name=models]")
        page.click("#report-form button[type=submit]")
        page.wait_for_selector("body[data-report=shown]", timeout=120_000)
        cli = subprocess.run([COACHLAB, "report", "dog", "--study", slug, "--cohort", "synthetic", "--models",
                              "--models-bootstrap", "0", "--format", "html", "--database-url", site.settings.database_url],
                             capture_output=True, text=True, check=True).stdout
        shown = page.locator("#report h2").all_inner_texts()
        assert len(shown) > len(plain)
        assert [t.casefold() for t in shown] == [unescape(t).casefold() for t in re.findall(r"<h2>(.*?)</h2>", cli)]
        no_sideways_scroll(page)
        shot(page, f"console-data-models-{page.size}")


def until(read, what: str, seconds: float = 90):
    """read() once it is truthy (the server computes some things in the background)."""
    deadline = time.monotonic() + seconds
    while not (value := read()):
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.25)
    return value


def started(page) -> int:
    return int(page.inner_text("[data-number=started] strong"))


def answer_to_monitor(page, site, slug: str, answers: int) -> None:
    """Participants answer through the API while the monitor shows them: from each answer's commit (its 201)
    to the monitor's row showing the participant's next trial, p95 over `answers` answers, printed."""
    lags = []
    with httpx.Client(base_url=site.url, timeout=30) as client:
        while len(lags) < answers:
            r = client.post(f"/api/studies/{slug}/participants", json={"platform": "direct"})
            assert r.status_code == 201, r.text
            person = r.json()
            row = f"#present tr[data-participant='{person['participant_id']}']"
            page.wait_for_selector(row)
            while len(lags) < answers and (trial := current_trial(client, person))["phase"] not in ("questionnaire", "done"):
                before = page.get_attribute(row, "data-trial")
                assert answer(client, person, trial, 10.0).status_code == 201
                committed = time.perf_counter()
                wait_until(page, "([sel, was]) => document.querySelector(sel)?.dataset.trial !== was", [row, before])
                lags.append(time.perf_counter() - committed)
                if len(lags) == 5:
                    shot(page, f"console-monitor-answering-{page.size}")  # someone in the study, mid-trials
    lags.sort()
    p95 = lags[min(len(lags) - 1, int(round(0.95 * len(lags))) - 1)]
    print(f"\nmonitor at {page.size}: answer committed -> shown, p95 over {len(lags)} answers {p95 * 1000:.0f} ms "
          f"(median {lags[len(lags) // 2] * 1000:.0f} ms, max {lags[-1] * 1000:.0f} ms)")


class InThread(threading.Thread):
    """A crowd's library call in a thread of its own (Playwright's loop holds this one); join() waits for it and
    raises what it raised."""

    def __init__(self, call, what: str, timeout: float):
        super().__init__(daemon=True)
        self.call, self.what, self.timeout, self.result, self.error = call, what, timeout, None, None
        self.start()

    def run(self) -> None:
        try:
            self.result = self.call()
        except BaseException as exc:  # noqa: BLE001 (said by join)
            self.error = exc

    def join(self) -> None:
        super().join(self.timeout)
        assert not self.is_alive(), f"{self.what} did not finish"
        if self.error:
            raise self.error


def dog_crowd(site, slug: str, participants: int, seed: int = 1) -> InThread:
    """`coachlab crowd --study SLUG`'s library call for a dog study."""
    from study.dog.crowd import run_crowd

    return InThread(lambda: run_crowd(site.url, participants, concurrency=2, seed=seed, study=slug), "the crowd", 120)


def robot_crowd(site, slug: str) -> InThread:
    """`coachlab crowd --study SLUG` for a robot study: the scripted trainer drives each live session over its
    socket."""
    from study.robot_study.crowd import run_crowd

    return InThread(lambda: run_crowd(site.url, 1, concurrency=1, seed=4, study=slug), "the robot crowd", 180)


def export(site, slug: str, name: str) -> list[dict]:
    text = api(site, "GET", f"/api/admin/studies/{slug}/export/{name}.csv").text
    return list(csv.DictReader(io.StringIO(text)))


def collaborator(site, slug: str) -> str:
    """A collaborator token for the study, as `coachlab token create --study SLUG` prints it."""
    made = subprocess.run([COACHLAB, "token", "--database-url", site.settings.database_url, "create", "--study", slug,
                           "--label", "Ada", "--format", "json"], capture_output=True, text=True, check=True)
    return json.loads(made.stdout)["token"]


def test_a_collaborator_sees_only_its_study(new_page, site):
    """A collaborator token (`coachlab token create --study SLUG`) lists only its study; another study's pages,
    data and report are refused in the page, not shown; revoked (`coachlab token revoke ID`) while the monitor
    streams, the page signs out by itself."""
    slug = "shared"
    assert api(site, "POST", "/api/admin/studies", json={"slug": slug, "kind": "dog"}).status_code == 201
    token = collaborator(site, slug)
    page = new_page(viewport={"width": 1024, "height": 768})
    page.goto(f"{site.url}/console/")
    page.wait_for_selector("#view-signin:not([hidden])")
    page.fill("#token", token)
    page.click("#signin-form button[type=submit]")
    page.wait_for_selector("body[data-ready=studies]")
    assert page.inner_text("#who") == f"collaborator · {slug}"
    assert [r.get_attribute("data-slug") for r in page.locator("#studies tbody tr").all()] == [slug]
    assert page.locator("#new-study").is_hidden()  # only the admin creates studies
    for where, view in (("#s/dog/links", "links"), ("#s/dog/monitor", "monitor"), ("#s/dog/data", "data"),
                        ("#s/dog/p/0123456789abcdef", "participant")):
        page.evaluate("(h) => { location.hash = h; }", where)
        page.wait_for_selector(f"body[data-ready='{view}:error']")
        assert "may not see this study" in page.inner_text("#banner")
    for path in ("report.html", "export.zip", "export/responses.csv", "audit"):
        assert httpx.get(f"{site.url}/api/admin/studies/dog/{path}", headers=bearer(token)).status_code == 403, path
    go(page, f"#s/{slug}/links", "links")
    assert page.inner_text("#banner") == ""
    go(page, f"#s/{slug}/data", "data")  # its own study's ZIP it may take, and that is audited as its
    with page.expect_download() as downloading:
        page.click("#download")
    assert "participants.csv" in zipfile.ZipFile(downloading.value.path()).namelist()
    assert api(site, "GET", f"/api/admin/studies/{slug}/audit").json()[-1]["actor"].startswith("collaborator")
    go(page, f"#s/{slug}/monitor", "monitor")  # revoked while its monitor streams: signed out by the stream itself
    page.wait_for_selector("body[data-monitor=open]")
    page.evaluate("window.notReloaded = true")
    subprocess.run([COACHLAB, "token", "--database-url", site.settings.database_url, "revoke", token.split(".")[1]],
                   capture_output=True, text=True, check=True)
    page.wait_for_selector("#view-signin:not([hidden])", timeout=15_000)
    assert page.inner_text("#signin-error").startswith("Signed out: ") and page.evaluate("window.notReloaded")
    assert page.evaluate("sessionStorage.length") == 0


ROBOT = {"algorithms": ["coach"], "budget_seconds": 15, "practice_seconds": 2, "test_episodes": 2, "curve_every": 5,
         "probe_episodes": 2}
"""A short robot study, COACH only (its credit goes d decisions back)."""


def watching(pages, delay: int) -> None:
    """Each watch view shows the driver's frames and presses, each credited d decisions back (or not yet); the
    pages watch at the same time (the session's training lasts seconds)."""
    first = {}
    for page in pages:
        page.wait_for_selector("body[data-ready=watch]")
        page.wait_for_selector("body[data-watch=connected]")
        first[page.size] = int(wait_until(page, "Number(document.body.dataset.watchStep || 0)"))
    for page in pages:
        page.wait_for_selector("#watch-presses li:nth-child(3)", timeout=30_000)
        assert int(page.evaluate("document.body.dataset.watchStep")) > first[page.size]  # the arena follows the driver
        shown = page.evaluate("[...document.querySelectorAll('#watch-presses li')].map((li) => [li.dataset.step,"
                              " li.dataset.credited])")  # at once: presses keep arriving on top of the list
        for step, credited in shown:
            assert credited == "" or int(credited) == int(step) - delay, (step, credited)
        assert page.evaluate("document.querySelector('#watch-camera').src.startsWith('data:image/')")
        no_sideways_scroll(page)
        shot(page, f"console-watch-{page.size}", full_page=False)


def test_watch_a_robot_participant_then_replay_their_session(new_page, site):
    """A robot study's participant (the scripted trainer) watched while they train, from the monitor's link at
    1280x800 and by its address at 1024x768 at once: frames and presses arrive, the pages send nothing; their
    page: curve, test and score; then the replay of their session: a press given at step s is credited at
    s - d, with the probabilities the timeline computes (and the learner reported live, in live_events.csv), of a
    session `coachlab replay` replays exactly; 4x playback."""
    wide, narrow = signed_in(new_page, site, "1280x800"), signed_in(new_page, site, "1024x768")
    slug, delay = "robot-flow", RealtimeCoachConfig().delay
    assert api(site, "POST", "/api/admin/studies", json={"slug": slug, "kind": "robot", "protocol": ROBOT}).status_code == 201
    assert api(site, "PATCH", f"/api/admin/studies/{slug}", json={"status": "open"}).status_code == 200
    go(wide, f"#s/{slug}/monitor", "monitor")
    crowd = robot_crowd(site, slug)
    wait_until(wide, "[...document.querySelectorAll('#present tr')].some((r) => r.textContent.includes('training')"
                     " && r.querySelector('a[data-watch]'))", timeout=60_000)
    sid = wide.locator("#present tr:has-text('training') a[data-watch]").get_attribute("data-watch")
    shot(wide, f"console-monitor-robot-{wide.size}", full_page=False)
    sent = []
    for page in (wide, narrow):
        page.on("websocket", lambda ws: ws.on("framesent", sent.append) if "/ws/watch/" in ws.url else None)
    wide.locator(f"#present a[data-watch='{sid}']").click()
    go(narrow, f"#s/{slug}/watch/{sid}", "watch")
    watching((wide, narrow), delay)
    other = collaborator(site, "dog")  # another study's collaborator may not watch, nor replay, this session
    outsider = new_page(viewport={"width": 1024, "height": 768})
    outsider.goto(f"{site.url}/console/#token={other}")
    outsider.wait_for_selector("body[data-ready=studies]")
    go(outsider, f"#s/{slug}/watch/{sid}", "watch")
    outsider.wait_for_selector("body[data-watch=refused]")
    assert outsider.locator("#watch-presses li").count() == 0 and not outsider.evaluate("document.body.dataset.watchStep")
    assert httpx.get(f"{site.url}/api/admin/live-sessions/{sid}/timeline", headers=bearer(other)).status_code == 403
    go(outsider, f"#s/{slug}/replay/{sid}", "replay:error")  # the replay view is refused too, and shows nothing
    assert "may not see this study" in outsider.inner_text("#banner")
    assert outsider.locator("#replay-presses tbody tr").count() == 0
    crowd.join()
    assert crowd.result.completed == 1 and sent == []  # a watcher never says anything on its socket
    settled(httpx.Client(base_url=site.url), sid, ADMIN_TOKEN)

    # 4. the participant: their training curve, test and score, links to their sessions
    person = export(site, slug, "robot_participants")[0]
    assert person["training_session_id"] == sid
    curve = until(lambda: export(site, slug, "robot_curves"), "the training curve")  # measured after the test
    for page in (wide, narrow):
        go(page, f"#s/{slug}/p/{person['participant_id']}", "participant")
        assert page.locator("#participant-chart circle").count() == len(curve) > 0
        assert page.inner_text("[data-fact=score]") == person["score"] != ""
        assert page.inner_text("[data-fact='test episodes']").startswith(
            f"{person['test_successes']} of {person['test_episodes']}")
        no_sideways_scroll(page)
        shot(page, f"console-robot-participant-{page.size}")
    narrow.click(f"a[data-replay='{sid}']")
    narrow.wait_for_selector("body[data-ready=replay]")

    # 6. the replay, from the timeline `coachlab replay` computes
    timeline = api(site, "GET", f"/api/admin/live-sessions/{sid}/timeline").json()
    go(wide, f"#s/{slug}/replay/{sid}", "replay")
    rows = wide.locator("#replay-presses tbody tr")
    assert rows.count() == len(timeline["presses"]) > 0
    k, press = next((i, p) for i, p in enumerate(timeline["presses"]) if p["credited_step"] is not None)
    rows.nth(k).click()
    box = wide.locator("#replay-press")
    box.wait_for()
    assert int(box.get_attribute("data-step")) == press["step"]
    assert int(box.get_attribute("data-credited")) == press["credited_step"] == press["step"] - delay
    decision = next(d for d in timeline["decisions"] if d["step"] == press["credited_step"])
    chosen = ACTIONS.index(decision["action"]) if isinstance(decision["action"], str) else decision["action"]
    before = box.locator("td[data-when=before]").nth(chosen).inner_text()
    after = box.locator("td[data-when=after]").nth(chosen).inner_text()
    assert (before, after) == (f"{press['probs_before'][chosen] * 100:.1f}%", f"{press['probs_after'][chosen] * 100:.1f}%")
    logged = [e for e in csv.DictReader(io.StringIO(api(site, "GET", "/api/admin/export/live_events.csv").text))
              if e["session_id"] == sid and e["kind"] == "feedback" and int(e["step"]) == press["step"]]
    assert logged and int(logged[0]["credited_step"]) == press["credited_step"]  # as the learner said it live
    assert f"{json.loads(logged[0]['probs'])[chosen] * 100:.1f}%" == before
    replayed = subprocess.run([COACHLAB, "replay", sid, "--database-url", site.settings.database_url],
                              capture_output=True, text=True)
    assert replayed.returncode == 0, replayed.stdout + replayed.stderr  # `coachlab replay`: every decision matches
    assert wide.locator(f"#replay-svg rect.given[data-step='{press['step']}']").count() >= 1
    assert wide.locator(f"#replay-svg circle.credited[data-step='{press['credited_step']}']").count() >= 1
    no_sideways_scroll(wide)
    shot(wide, f"console-replay-{wide.size}", full_page=False)
    narrow.click("#replay-speed")  # 4x
    narrow.click("#replay-play")
    start = int(narrow.evaluate("document.body.dataset.replayStep"))
    narrow.wait_for_timeout(1000)
    moved = int(narrow.evaluate("document.body.dataset.replayStep")) - start
    narrow.click("#replay-play")
    assert moved > 60  # 4x of 30 decisions a second, less the browser's frame jitter
    no_sideways_scroll(narrow)
    shot(narrow, f"console-replay-{narrow.size}", full_page=False)


def test_a_three_minute_session_replays_at_once(new_page, site):
    """The replay view of a 3-minute session (5,400 decisions), measured at 1280x800 and printed (the figure is in
    docs/console.md; tests do not assert on wall-clock time): the session is stored as a released one is, the app
    makes and stores its timeline in the background (timed from the session's last batch), then the view is opened
    first (the stored timeline read) and again (the copy the app keeps), each from the address to drawn."""
    console = signed_in(new_page, site, "1280x800")
    sid = offline_session(site.settings.database_url, seconds=180, label="replay-bench")
    stored = time.perf_counter()
    stored_timeline(site.settings.database_url, sid)
    made = time.perf_counter() - stored
    times = []
    for _ in ("first", "again"):
        go(console, "#studies", "studies")
        started = time.perf_counter()
        go(console, f"#s/robot/replay/{sid}", "replay")
        times.append((time.perf_counter() - started,
                      *(int(console.evaluate(f"document.body.dataset.{k}")) for k in ("replayFetchMs", "replayDrawMs"))))
    decisions = int(console.evaluate("document.querySelector('#replay-scrub').max"))
    assert decisions >= 5_400
    (first, first_fetch, first_draw), (again, fetch, draw) = times
    print(f"\nreplay view of {decisions} decisions at 1280x800: timeline made and stored {made * 1000:.0f} ms after the "
          f"session's last batch; first open {first * 1000:.0f} ms (timeline {first_fetch} ms, read from the database; "
          f"drawn in {first_draw} ms), again {again * 1000:.0f} ms (timeline {fetch} ms, drawn in {draw} ms)")
    shot(console, "console-replay-3min", full_page=False)


def test_what_participants_and_protocols_wrote_is_shown_as_text(new_page, site):
    """A study title and a questionnaire answer made of HTML appear as the characters typed, on the studies list,
    the monitor and the participant's page; nothing of it becomes an element."""
    slug, html = "markup", '<img src="x" data-injected="1"><b data-injected="1">bold</b>'
    assert api(site, "POST", "/api/admin/studies", json={"slug": slug, "kind": "dog", "title": html}).status_code == 201
    assert api(site, "PATCH", f"/api/admin/studies/{slug}", json={"status": "open"}).status_code == 200
    with httpx.Client(base_url=site.url, timeout=30) as client:
        person = client.post(f"/api/studies/{slug}/participants", json={"platform": "direct"}).json()
        while (trial := current_trial(client, person))["phase"] != "questionnaire":
            assert answer(client, person, trial, 5.0).status_code == 201
        answers = {"learning": 5, "change": "got worse", "dog_owner": "no", "strategy": html}
        assert submit_questionnaire(client, person, answers).status_code == 201
    page = signed_in(new_page, site, "1280x800")
    assert page.inner_text(f"#studies tr[data-slug={slug}] .muted") == html
    go(page, f"#s/{slug}/monitor", "monitor")
    assert html in [td.inner_text() for td in page.locator("#answers td").all()]
    go(page, f"#s/{slug}/p/{person['participant_id']}", "participant")
    assert html in [td.inner_text() for td in page.locator("#participant-questionnaire td").all()]
    assert page.locator("[data-injected]").count() == 0
