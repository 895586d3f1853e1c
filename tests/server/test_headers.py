"""Security headers over real HTTP: the participant pages' Content-Security-Policy (MTurk may frame
them, nothing else loads), nosniff and Referrer-Policy on every response, and `/docs` from local files;
a 405's `Allow`, on every route.

That the pages still work under the policy, with nothing refused, is checked in Chromium
(tests/static/test_page_policy.py); here, what the server sends and what the pages' HTML asks for.
"""

from __future__ import annotations

import re
from html.parser import HTMLParser

import httpx
import pytest

from server.core.config import Settings
from server.core.web import METHODS
from tests.conftest import ADMIN_TOKEN, LiveServer

PAGES = ["/study/", "/robot-study/", "/live/"]
"""The participant pages (server.core.app mounts them; /live/ is served from static/ as a whole)."""
MTURK_FRAMING = "'self' https://www.mturk.com https://workersandbox.mturk.com"


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    url = f"sqlite:///{tmp_path_factory.mktemp('headers') / 'study.db'}"
    with LiveServer(Settings(database_url=url, admin_token=ADMIN_TOKEN)) as server, \
            httpx.Client(base_url=server.url, timeout=30) as c:
        yield c


def directives(policy: str) -> dict[str, list[str]]:
    parsed = {}
    for part in filter(None, (p.strip() for p in policy.split(";"))):
        name, *values = part.split()
        assert name not in parsed, f"{name} given twice"
        parsed[name] = values
    return parsed


class Tags(HTMLParser):
    """What a page's HTML loads and runs: script and style sheet URLs, inline scripts, style elements and attributes."""

    def __init__(self):
        super().__init__()
        self.urls: list[str] = []
        self.inline: list[str] = []
        self._in_script = False

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if "style" in attrs or tag == "style" or any(a.startswith("on") for a in attrs):
            self.inline.append(f"<{tag} {attrs}>")
        if tag == "script":
            self._in_script = "src" not in attrs
            self.urls += [attrs["src"]] if "src" in attrs else []
        if tag == "link":
            self.urls.append(attrs["href"])

    def handle_endtag(self, tag):
        if tag == "script":
            self._in_script = False

    def handle_data(self, data):
        if self._in_script and data.strip():
            self.inline.append(data.strip()[:60])


def tags(html: str) -> Tags:
    parser = Tags()
    parser.feed(html)
    return parser


@pytest.mark.parametrize("path", PAGES)
def test_a_participant_page_may_be_framed_by_mturk_and_loads_only_its_own_origin(client, path):
    page = client.get(path)
    assert page.status_code == 200
    policy = directives(page.headers["content-security-policy"])
    assert " ".join(policy["frame-ancestors"]) == MTURK_FRAMING
    assert "x-frame-options" not in page.headers  # it cannot name MTurk, and would override frame-ancestors
    assert policy["default-src"] == ["'none'"]
    assert policy["script-src"] == ["'self'"] and policy["style-src"] == ["'self'"]  # no inline code, no other host
    assert policy["connect-src"] == ["'self'"]  # the API and the live session's WebSocket, same origin
    assert policy["img-src"] == ["'self'", "data:"]  # the camera's PNG frames and the blank favicon are data: URLs
    assert policy["base-uri"] == ["'none'"]
    assert policy["form-action"] == ["https://www.mturk.com", "https://workersandbox.mturk.com"]  # the HIT's submit
    assert page.headers["x-content-type-options"] == "nosniff"
    assert page.headers["referrer-policy"] == "strict-origin-when-cross-origin"
    # what the page's HTML asks for fits that policy: same-origin files only, nothing inline
    found = tags(page.text)
    assert found.inline == []
    for url in found.urls:
        assert not re.match(r"^[a-z]+:", url) or url == "data:,", url
        if url != "data:,":
            asset = client.get(httpx.URL(f"{client.base_url}{path}").join(url))
            assert asset.status_code == 200, url
            assert asset.headers["x-content-type-options"] == "nosniff"


def test_every_response_gets_the_headers_errors_too(client):
    for response in (client.get("/api/study"), client.get("/nowhere"),
                     client.post("/api/participants", content=b"x" * 70_000, headers={"Content-Type": "application/json"}),
                     client.get("/study/dog.js")):
        assert response.headers["x-content-type-options"] == "nosniff", response.url
        assert response.headers["referrer-policy"] == "strict-origin-when-cross-origin"
        assert "frame-ancestors" in response.headers["content-security-policy"]


def test_docs_load_swagger_ui_from_this_server_only(client):
    page = client.get("/docs")
    assert page.status_code == 200 and "SwaggerUIBundle" in page.text
    found = tags(page.text)
    assert [u for u in found.urls if re.match(r"^[a-z]+:|^//", u)] == []  # no CDN, no other host
    for url in found.urls:
        asset = client.get(url)
        assert asset.status_code == 200 and len(asset.content) > 1000, url
    policy = directives(page.headers["content-security-policy"])
    scripts = [s for s in policy["script-src"] if s != "'self'"]
    assert scripts and all(s.startswith("'sha256-") for s in scripts)  # the page's own inline script, by its hash
    assert policy["connect-src"] == ["'self'"] and policy["frame-ancestors"] == ["'none'"]
    assert "validatorUrl" in page.text  # the badge that would call swagger.io is off
    assert client.get("/redoc").status_code == 404  # ReDoc would load its script and Google's fonts from CDNs


UNDOCUMENTED_ROUTES = {"/": {"GET"}, "/docs": {"GET"}, "/openapi.json": {"GET", "HEAD"}}
"""The routes the OpenAPI document leaves out, and their methods (Starlette's own route adds HEAD)."""


def test_a_method_a_route_does_not_take_is_405_naming_the_ones_it_does(client):
    spec = client.get("/openapi.json").json()
    routes = {path: {m.upper() for m in item} for path, item in spec["paths"].items()} | UNDOCUMENTED_ROUTES
    assert routes["/api/robot-study/participants/{participant_id}/test"] == {"GET", "POST"}  # two routes, one path
    for path, methods in routes.items():
        url = re.sub(r"\{[a-z_]+\}", "x1", path)
        for method in sorted(set(METHODS) - methods):
            reply = client.request(method, url, json={} if method in ("POST", "PUT", "PATCH") else None)
            assert (reply.status_code, reply.headers.get("allow")) == (405, ", ".join(sorted(methods))), (method, path)
            if method != "HEAD":
                assert reply.json() == {"detail": "Method Not Allowed"}
            assert reply.headers["x-content-type-options"] == "nosniff"


@pytest.mark.parametrize("path", [*PAGES, "/study/dog.js", "/docs/assets/swagger-ui.css"])
def test_the_pages_take_get_and_head_only(client, path):
    assert client.head(path).status_code == 200
    for method in ("OPTIONS", "POST", "PUT", "DELETE"):
        reply = client.request(method, path)
        assert (reply.status_code, reply.headers.get("allow")) == (405, "GET, HEAD"), (method, path)
        assert reply.json() == {"detail": "Method Not Allowed"}


def test_a_page_without_its_slash_redirects_to_it_with_the_query(client):
    for page in PAGES:
        reply = client.get(f"{page.rstrip('/')}?PROLIFIC_PID=abc&STUDY_ID=s")
        assert (reply.status_code, reply.headers["location"]) == (307, f"{client.base_url}{page}?PROLIFIC_PID=abc&STUDY_ID=s")
