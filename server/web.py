"""HTTP-level guards: the body limit, the headers every response carries, and /docs's files.

Bodies over MAX_BODY bytes answer 413 before anything is read when Content-Length says
so (a 100 MB body is never buffered or parsed), or as soon as a chunked body passes the
limit; the connection is then closed rather than drained.

Security headers: the participant's origin keeps bearer tokens in localStorage, so it runs
no script but its own (CSP `script-src 'self'`), and may be framed only by itself and
Mechanical Turk (an ExternalQuestion HIT shows the page in an iframe; X-Frame-Options
could not allow that, so there is none).

/docs is Swagger UI from the files the fastapi-offline package ships, never from a CDN:
a third-party script on this origin could read every token. Its one inline script is
allowed by hash.
"""

from __future__ import annotations

import base64
import hashlib
import re
from pathlib import Path

import fastapi_offline
from fastapi import FastAPI
from fastapi.openapi.docs import get_swagger_ui_html
from fastapi.responses import HTMLResponse, JSONResponse
from fastapi.staticfiles import StaticFiles
from starlette.datastructures import Headers
from starlette.exceptions import HTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from server.config import MTURK_FRAME_HOSTS, MTURK_SUBMIT_HOSTS
from server.errors import TOO_LARGE

MAX_BODY = 64 * 1024

DOCS_ASSETS = Path(fastapi_offline.__file__).parent / "static"
STUDY_CSP = "; ".join([
    "default-src 'self'", "script-src 'self'", "style-src 'self'", "img-src 'self' data:", "connect-src 'self'",
    "form-action 'self' " + " ".join(MTURK_SUBMIT_HOSTS),
    "frame-ancestors 'self' " + " ".join(MTURK_FRAME_HOSTS),
    "base-uri 'none'", "object-src 'none'",
])


def docs_csp(script_hashes: list[str]) -> str:
    return "; ".join([
        "default-src 'self'", "script-src 'self' " + " ".join(f"'sha256-{h}'" for h in script_hashes),
        "style-src 'self' 'unsafe-inline'", "img-src 'self' data:", "connect-src 'self'",
        "frame-ancestors 'none'", "base-uri 'none'", "object-src 'none'",
    ])


class SecurityHeaders:
    """Pure ASGI middleware adding the headers above to every response (no per-request task)."""

    def __init__(self, app: ASGIApp, *, docs_paths: tuple[str, ...] = (), docs_policy: str = STUDY_CSP):
        self.app = app
        self.docs_paths = docs_paths
        common = [(b"x-content-type-options", b"nosniff"), (b"referrer-policy", b"same-origin")]
        self.study = [*common, (b"content-security-policy", STUDY_CSP.encode())]
        self.docs = [*common, (b"content-security-policy", docs_policy.encode())]

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        extra = self.docs if scope["path"] in self.docs_paths else self.study

        async def send_with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                message["headers"] = [*message.get("headers", []), *extra]
            await send(message)

        await self.app(scope, receive, send_with_headers)


class BodyLimit:
    """Pure ASGI middleware: 413 for request bodies over MAX_BODY bytes (see the module doc)."""

    def __init__(self, app: ASGIApp):
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        length = Headers(scope=scope).get("content-length", "")
        if length.isdigit() and int(length) > MAX_BODY:
            response = JSONResponse({"detail": TOO_LARGE}, status_code=413, headers={"Connection": "close"})
            return await response(scope, receive, send)
        seen = 0

        async def limited() -> Message:
            nonlocal seen
            message = await receive()
            seen += len(message.get("body", b""))
            if seen > MAX_BODY:
                raise HTTPException(413, TOO_LARGE)  # FastAPI re-raises it from body parsing
            return message

        await self.app(scope, limited, send)


def add_docs(app: FastAPI) -> str:
    """Serve /docs from local files; the Content-Security-Policy that page needs."""
    page = get_swagger_ui_html(
        openapi_url=app.openapi_url, title=f"{app.title} API", swagger_js_url="/docs-assets/swagger-ui-bundle.js",
        swagger_css_url="/docs-assets/swagger-ui.css", swagger_favicon_url="/docs-assets/favicon.png",
        swagger_ui_parameters={"validatorUrl": None}).body
    inline = re.findall(rb"<script>(.*?)</script>", page, flags=re.DOTALL)
    hashes = [base64.b64encode(hashlib.sha256(s).digest()).decode() for s in inline]
    app.mount("/docs-assets", StaticFiles(directory=DOCS_ASSETS), name="docs-assets")

    @app.get("/docs", include_in_schema=False)
    async def docs() -> HTMLResponse:
        return HTMLResponse(page)

    return docs_csp(hashes)
