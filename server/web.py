"""HTTP-level guards: the request body limit.

Bodies over MAX_BODY bytes answer 413 before anything is read when Content-Length says
so (a 100 MB body is never buffered or parsed), or as soon as a chunked body passes the
limit; the connection is then closed rather than drained.
"""

from __future__ import annotations

from fastapi.responses import JSONResponse
from starlette.datastructures import Headers
from starlette.exceptions import HTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from server.errors import TOO_LARGE

MAX_BODY = 64 * 1024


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
