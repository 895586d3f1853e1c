"""HTTP-level guards: the request body limit, the security headers of every response, and a 405's `Allow`.

Bodies over MAX_BODY bytes answer 413 before anything is read when Content-Length says
so (a 100 MB body is never buffered or parsed), or as soon as a chunked body passes the
limit; the connection is then closed rather than drained.

Every response carries PAGE_POLICY as its Content-Security-Policy unless its route set one
(`/docs` does), `X-Content-Type-Options: nosniff` and REFERRER_POLICY. The policy admits
what the participant pages (static/dog, static/robot_study, static/live) load and nothing else:
their own modules and style sheets, fetches and the live session's WebSocket to the same
origin, data: images (the camera's PNG frames, the blank favicon), the HIT form's post to
Mechanical Turk, and framing by MTurk, which shows an external HIT inside an iframe (so no
X-Frame-Options, which cannot name other origins). Inline scripts and style attributes are
refused: the pages have none (they set styles through the CSSOM, which CSP allows).

A 405 names in `Allow` every method the app's routes take at its path (RFC 9110, 15.5.6):
Starlette's router answers for the first route whose path matches, so where two routes share
a path (GET and POST .../test) it named only one.
"""

from __future__ import annotations

from fastapi.responses import JSONResponse
from starlette.datastructures import Headers, MutableHeaders
from starlette.exceptions import HTTPException
from starlette.routing import BaseRoute, Match, Mount
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from server.core.errors import TOO_LARGE

MAX_BODY = 64 * 1024
MTURK = "https://www.mturk.com https://workersandbox.mturk.com"
"""The origins that frame an external HIT and take its submission (the page's MTURK_HOSTS)."""
PAGE_POLICY = "; ".join([
    "default-src 'none'",
    "script-src 'self'",
    "style-src 'self'",
    "img-src 'self' data:",
    "connect-src 'self'",  # CSP Level 3: 'self' also matches ws: and wss: to the same host and port
    "base-uri 'none'",
    f"form-action {MTURK}",
    f"frame-ancestors 'self' {MTURK}",
])
REFERRER_POLICY = "strict-origin-when-cross-origin"
"""Same-origin requests keep the full URL; another origin gets the origin alone, never the path
or query, where the platforms' links carry worker, assignment and Prolific ids."""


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


class SecurityHeaders:
    """Pure ASGI middleware: PAGE_POLICY (unless the route set a policy), nosniff and REFERRER_POLICY on every response."""

    def __init__(self, app: ASGIApp):
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)

        async def with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                headers = MutableHeaders(scope=message)
                headers.setdefault("Content-Security-Policy", PAGE_POLICY)
                headers["X-Content-Type-Options"] = "nosniff"
                headers["Referrer-Policy"] = REFERRER_POLICY
            await send(message)

        await self.app(scope, receive, with_headers)


METHODS = ("GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS", "TRACE")
"""The methods an OpenAPI path item can hold, the ones `route_methods` asks the routes about."""


def route_methods(routes: list[BaseRoute], path: str, root_path: str = "") -> list[str]:
    """The methods (sorted) the routes take at `path`, asked of each route as the router asks it.

    Mounts are left out: a mount takes every method at every path under it (its app answers for itself)."""
    def taken(method: str) -> bool:
        scope = {"type": "http", "method": method, "path": path, "root_path": root_path}
        return any(not isinstance(r, Mount) and r.matches(dict(scope))[0] is Match.FULL for r in routes)

    return sorted(filter(taken, METHODS))


class AllowMethods:
    """Pure ASGI middleware: a 405 gets `Allow` naming every method the app's routes take at its path.

    The path is read before routing (a mount changes the root path for its app); where no route owns it,
    the answering app's own `Allow` stands (the static pages': GET, HEAD)."""

    def __init__(self, app: ASGIApp):
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        app, path, root_path = scope["app"], scope["path"], scope.get("root_path", "")

        async def with_allow(message: Message) -> None:
            if message["type"] == "http.response.start" and message["status"] == 405:
                methods = route_methods(app.router.routes, path, root_path)
                if methods:
                    MutableHeaders(scope=message)["Allow"] = ", ".join(methods)
            await send(message)

        await self.app(scope, receive, with_allow)
