"""Fixtures of the page tests: a live server, Chromium, and pages at the three sizes a participant uses."""

from __future__ import annotations

import pytest

from server.config import Settings
from tests.conftest import ADMIN_TOKEN, CHROMIUM_FLAGS, LiveServer

SIZES = {
    "desktop": {"viewport": {"width": 1280, "height": 800}},
    "portrait": {"viewport": {"width": 390, "height": 844}, "has_touch": True, "is_mobile": True},
    "landscape": {"viewport": {"width": 844, "height": 390}, "has_touch": True, "is_mobile": True},
}
"""1280x800 with a mouse, a phone upright and on its side (touch)."""


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    url = f"sqlite:///{tmp_path_factory.mktemp('page') / 'page.db'}"
    with LiveServer(Settings(database_url=url, admin_token=ADMIN_TOKEN)) as server:
        yield server


@pytest.fixture(scope="module")
def browser(chromium):
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium, args=CHROMIUM_FLAGS)
        yield b
        b.close()


@pytest.fixture
def new_page(browser):
    """Pages in fresh browser contexts; any uncaught page error fails the test."""
    contexts, errors = [], []

    def make(**options):
        # reduced motion (a real setting people use) shortens each move's animation to 150 ms
        context = browser.new_context(**{"viewport": {"width": 1100, "height": 900}, "reduced_motion": "reduce", **options})
        contexts.append(context)
        page = context.new_page()
        page.on("pageerror", lambda e: errors.append(str(e)))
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
