"""Browser fixtures for the page tests: Debian's Chromium through Playwright, fresh contexts."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import CHROMIUM_FLAGS

ARTIFACTS = Path("test-artifacts")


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
        # reduced motion (a real setting people use) shortens the dog page's move animation to 150 ms
        context = browser.new_context(**{"viewport": {"width": 1100, "height": 900}, "reduced_motion": "reduce", **options})
        contexts.append(context)
        page = context.new_page()
        page.on("pageerror", lambda e: errors.append(str(e)))
        return page

    yield make
    for context in contexts:
        context.close()
    assert errors == [], errors


def shot(page, name: str, full_page: bool = True) -> Path:
    """A screenshot in test-artifacts/ (CI keeps them), for a person to look at."""
    ARTIFACTS.mkdir(exist_ok=True)
    path = ARTIFACTS / f"{name}.png"
    page.screenshot(path=str(path), full_page=full_page)
    return path
