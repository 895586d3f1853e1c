"""The app under uvicorn, as `coachlab serve` runs it (tests and benchmarks run it the same way).

uvicorn's own limits are set here: a connection whose request headers do not arrive
within `header_timeout` seconds is closed (uvicorn itself would hold a half-sent request
forever), SIGTERM waits at most GRACEFUL_SHUTDOWN_S for requests in flight, and worker processes
get WORKER_HEALTHCHECK_S to start. uvicorn's log lines name each request and socket with its
query string: a `token=` in it (the sockets' tokens: a participant's, a live session's, the admin's
or a collaborator's on /ws/watch) is written as `token=...` (TokenRedaction).
"""

from __future__ import annotations

import asyncio
import logging
import re

import uvicorn
from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol

GRACEFUL_SHUTDOWN_S = 10
WORKER_HEALTHCHECK_S = 60
"""How long a worker process may take to answer uvicorn's supervisor (its start included):
uvicorn's 5 s kills and restarts, forever, workers that import slowly on a busy machine."""


class GuardedHttp(HttpToolsProtocol):
    """uvicorn's httptools protocol with a deadline for each request's headers."""

    def __init__(self, config: uvicorn.Config, *args, **kwargs):
        super().__init__(config, *args, **kwargs)
        self.header_timeout: float = config.header_timeout
        self._header_timer: asyncio.TimerHandle | None = None

    def connection_made(self, transport) -> None:
        super().connection_made(transport)
        self._arm()

    def on_message_begin(self) -> None:
        super().on_message_begin()
        self._arm()

    def on_headers_complete(self) -> None:
        self._disarm()
        super().on_headers_complete()

    def connection_lost(self, exc: Exception | None) -> None:
        self._disarm()
        super().connection_lost(exc)

    def _arm(self) -> None:
        if self._header_timer is None:
            self._header_timer = self.loop.call_later(self.header_timeout, self._too_slow)

    def _disarm(self) -> None:
        if self._header_timer is not None:
            self._header_timer.cancel()
            self._header_timer = None

    def _too_slow(self) -> None:
        self._header_timer = None
        if not self.transport.is_closing():
            self.transport.close()


TOKEN_IN_QUERY = re.compile(r"([?&]token=)[^&\s\"]*")


class TokenRedaction(logging.Filter):
    """A log record's `token=` query values replaced by `...` (uvicorn passes the path as an argument)."""

    def filter(self, record: logging.LogRecord) -> bool:
        if isinstance(record.args, tuple) and any(isinstance(a, str) and "token=" in a for a in record.args):
            record.args = tuple(TOKEN_IN_QUERY.sub(r"\1...", a) if isinstance(a, str) else a for a in record.args)
        return True


REDACTION = TokenRedaction()


class ServerConfig(uvicorn.Config):
    """uvicorn.Config with GuardedHttp and a graceful-shutdown bound.

    WebSocket per-message compression is off: the live socket's frames are short JSON and
    a PNG already deflated, so compressing them again buys little and costs each frame
    CPU on the worker that ticks the sessions (docs/live.md, Speed)."""

    def __init__(self, app, *, header_timeout: float, **kwargs):
        super().__init__(app, http=GuardedHttp, timeout_graceful_shutdown=GRACEFUL_SHUTDOWN_S,
                         timeout_worker_healthcheck=WORKER_HEALTHCHECK_S, ws_per_message_deflate=False, **kwargs)
        self.header_timeout = header_timeout

    def configure_logging(self) -> None:
        """uvicorn's logging (in the server's process and each worker's), its loggers with TokenRedaction."""
        super().configure_logging()
        for name in ("uvicorn.error", "uvicorn.access"):
            logger = logging.getLogger(name)
            if REDACTION not in logger.filters:
                logger.addFilter(REDACTION)


def serve(app, *, host: str, port: int, header_timeout: float, workers: int = 1, **kwargs) -> None:
    """Run until stopped; `app` is an app, or an import string of a factory when workers > 1."""
    config = ServerConfig(app, host=host, port=port, workers=workers, factory=isinstance(app, str),
                          header_timeout=header_timeout, **kwargs)
    if workers == 1:
        uvicorn.Server(config).run()
        return
    from uvicorn.supervisors import Multiprocess

    Multiprocess(config, sockets=[config.bind_socket()]).run()
