"""Fixtures of the page tests: a live server, Chromium, pages at the three sizes a participant uses, a network blip."""

from __future__ import annotations

import socket
import threading

import pytest

from server.core.config import Settings
from tests.conftest import ADMIN_TOKEN, CHROMIUM_FLAGS, LiveServer

SIZES = {
    "desktop": {"viewport": {"width": 1280, "height": 800}},
    "portrait": {"viewport": {"width": 390, "height": 844}, "has_touch": True, "is_mobile": True},
    "landscape": {"viewport": {"width": 844, "height": 390}, "has_touch": True, "is_mobile": True},
}
"""1280x800 with a mouse, a phone upright and on its side (touch)."""


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """A real server (uvicorn, a SQLite file of its own) for one test module's pages."""
    url = f"sqlite:///{tmp_path_factory.mktemp('site') / 'site.db'}"
    with LiveServer(Settings(database_url=url, admin_token=ADMIN_TOKEN)) as server:
        yield server


@pytest.fixture(scope="module")
def browser(chromium):
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium, args=CHROMIUM_FLAGS)
        yield b
        b.close()


REPORT_VIOLATIONS = ("document.addEventListener('securitypolicyviolation', (e) => console.error("
                     "`CSP violation: ${e.effectiveDirective} refused ${e.blockedURI || 'inline code'}`))")
"""An init script: every Content-Security-Policy violation in any frame becomes a console error."""


def refused(message) -> bool:
    """A console message that says the page's Content-Security-Policy refused something."""
    return message.type == "error" and ("CSP violation" in message.text or "Content Security Policy" in message.text)


@pytest.fixture
def new_page(browser):
    """Pages in fresh browser contexts; any uncaught page error, or anything the pages'
    Content-Security-Policy refuses, fails the test."""
    contexts, errors = [], []

    def make(**options):
        # reduced motion (a real setting people use) shortens each move's animation to 150 ms
        context = browser.new_context(**{"viewport": {"width": 1100, "height": 900}, "reduced_motion": "reduce", **options})
        context.add_init_script(REPORT_VIOLATIONS)
        contexts.append(context)
        page = context.new_page()
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.on("console", lambda m: errors.extend([m.text] if refused(m) else []))
        return page

    yield make
    for context in contexts:
        context.close()
    assert errors == [], errors


@pytest.fixture
def page(new_page):
    return new_page()


@pytest.fixture
def animated_page(new_page):
    return new_page(reduced_motion="no-preference")


@pytest.fixture(params=list(SIZES))
def sized_page(request, new_page):
    """A page at each of the three sizes; `page.size` names it."""
    page = new_page(**SIZES[request.param])
    page.size = request.param
    return page


class Blip:
    """A TCP proxy in front of a server whose connections can be cut: a network blip.

    The page is opened through `url`; `cut()` drops every connection open at that moment
    (the browser sees them close, as when Wi-Fi drops), while new ones go through, to
    `target` (a port, which may change: a restarted server). While `deaf` is set, what
    the server sends is thrown away (the page's messages still arrive): lost answers.
    """

    def __init__(self, port: int):
        self.target = port
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.url = f"http://127.0.0.1:{self.listener.getsockname()[1]}"
        self.open: list[socket.socket] = []
        self.deaf = False
        self.lock = threading.Lock()

    def __enter__(self) -> Blip:
        threading.Thread(target=self._accept, daemon=True).start()
        return self

    def __exit__(self, *exc) -> None:
        self.listener.close()
        self.cut()

    def _accept(self) -> None:
        while True:
            try:
                client, _ = self.listener.accept()
            except OSError:
                return
            try:
                upstream = socket.create_connection(("127.0.0.1", self.target))
            except OSError:  # nothing listens there (a server restarting): refuse this one
                client.close()
                continue
            with self.lock:
                self.open += [client, upstream]
            for a, b, answers in ((client, upstream, False), (upstream, client, True)):
                threading.Thread(target=self._pump, args=(a, b, answers), daemon=True).start()

    def _pump(self, source: socket.socket, sink: socket.socket, answers: bool) -> None:
        try:
            while data := source.recv(65536):
                if not (answers and self.deaf):
                    sink.sendall(data)
        except OSError:
            pass
        for s in (source, sink):
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass

    def cut(self) -> None:
        with self.lock:
            dropped, self.open = self.open, []
        for s in dropped:
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            s.close()
