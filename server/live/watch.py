"""Watching a live session: its driver's frames and presses, read-only, on whichever worker the watcher is.

A driver hands the app's bus what it sends its own page (each frame, as sent) and, once their batch is
stored, the presses it applied (`{"type": "press", "value", "step", "credited_step"}`); the bus hands
them to the session's watchers. Nothing is encoded for the watchers that the page did not get already,
but for one frame with the camera image when a watcher joins (the page gets one only when the image
changes). Nothing is published for a session nobody watches: the driver asks `watched` first.

Two buses, one per backend (the app picks by its database):
- `LocalBus` (SQLite): the watchers of this process. A SQLite server runs one worker (one writer), so
  the driver and every watcher are in it.
- `PostgresBus` (PostgreSQL): several workers, or hosts, share one database, and a watcher's socket may
  land on another worker than the one ticking the session. PostgreSQL's own LISTEN/NOTIFY carries the
  messages between them: it is already there (no broker to run beside it), every worker already
  reaches it, and it delivers within the milliseconds the page needs. Each worker LISTENs on two
  channels: `coachlab_watching`, where a worker names a session as a watcher joins it and then
  every BEAT_S while it has watchers (so a driver elsewhere publishes only while somebody watches, and stops BEAT_S x 3
  after the last watcher left), and `coachlab_watch`, where a driver's worker publishes the frames and
  presses of the sessions watched elsewhere; watchers in the driver's own process get them directly.
  A NOTIFY payload holds at most 8000 bytes: a frame whose camera image does not fit goes without it
  (the watcher's page keeps the last image; the camera's images are far smaller, docs/console.md).
  A lost database connection is reopened every RETRY_S; meanwhile remote watchers get nothing.

A watcher's mailbox keeps the newest frame only (a slow watcher gets fewer frames, as a slow page
does), and its presses and errors in order. Whatever a watcher sends is answered with an error frame
(READ_ONLY) and goes nowhere: a watcher never reaches the driver, its session or the database.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import secrets
import time
from collections import deque

from starlette.websockets import WebSocket

from server.live.messages import READ_ONLY, SHUTTING_DOWN, BadMessage, error_json, parse

log = logging.getLogger("coachlab.live")

BEAT_S = 1.0
"""How often a worker with watchers names their sessions on `coachlab_watching`."""
RETRY_S = 1.0
NOTIFY_MAX = 7900
"""Payload bytes a NOTIFY takes (PostgreSQL's limit is 8000), with room for the prefix."""
MAX_ERRORS = 50
"""Error frames a watcher may have waiting; beyond, what it sends is dropped unanswered."""
OUTBOX = 10_000
"""NOTIFYs waiting to be sent; beyond, frames are dropped (a stalled database)."""
FRAMES, BEATS = "coachlab_watch", "coachlab_watching"


class Mailbox:
    """One watcher's messages to send: the newest frame (an unsent one is replaced), presses and errors in order."""

    def __init__(self) -> None:
        self.frame: str | None = None
        self.control: deque[str] = deque()
        self.wake = asyncio.Event()
        self.closed = False
        self.gone = False
        """The watcher went (its socket closed): nothing to close."""
        self.refused = None
        """The Close to close with when the watcher's token was refused since it joined."""

    def post(self, message: str, frame: bool) -> None:
        if frame:
            self.frame = message
        else:
            self.control.append(message)
        self.wake.set()

    def close(self) -> None:
        self.closed = True
        self.wake.set()


class LocalBus:
    """The watchers of this process, by session (see the module docstring)."""

    def __init__(self) -> None:
        self.local: dict[str, set[Mailbox]] = {}
        self.joined: set[str] = set()

    async def start(self) -> None:
        pass

    async def stop(self) -> None:
        for boxes in list(self.local.values()):
            for box in boxes:
                box.close()

    def watched(self, session_id: str) -> bool:
        """Somebody watches the session (anywhere): its driver publishes."""
        return session_id in self.local

    def greet(self, session_id: str) -> bool:
        """Whether a watcher joined since the driver last asked: it then publishes a frame with the camera."""
        if session_id in self.joined:
            self.joined.discard(session_id)
            return True
        return False

    def publish(self, session_id: str, message: str, frame: bool) -> None:
        """A message of the session's driver to its watchers (`frame`: one a newer frame may replace)."""
        self._deliver(session_id, message, frame)

    def _deliver(self, session_id: str, message: str, frame: bool) -> None:
        for box in self.local.get(session_id, ()):
            box.post(message, frame)

    def subscribe(self, session_id: str) -> Mailbox:
        box = Mailbox()
        self.local.setdefault(session_id, set()).add(box)
        self.joined.add(session_id)
        return box

    def unsubscribe(self, session_id: str, box: Mailbox) -> None:
        boxes = self.local.get(session_id)
        if boxes is not None:
            boxes.discard(box)
            if not boxes:
                del self.local[session_id]

    async def serve(self, ws: WebSocket, session_id: str, refusal=None, every: float = 5.0) -> None:
        """A watcher's socket (accepted, its token and study checked) until it goes or the server stops;
        `refusal()`, asked every `every` seconds, may close it meanwhile (a Close: a token revoked since)."""
        box = self.subscribe(session_id)
        reader = asyncio.create_task(self._read(ws, box))
        guard = asyncio.create_task(self._guard(box, refusal, every)) if refusal is not None else None
        try:
            while not box.closed:
                await box.wake.wait()
                box.wake.clear()
                while box.control or box.frame is not None:
                    if box.control:
                        message = box.control.popleft()
                    else:
                        message, box.frame = box.frame, None
                    await ws.send_text(message)
        except Exception:  # the page went (starlette's WebSocketDisconnect or a send on a closed socket)
            box.gone = True
        finally:
            self.unsubscribe(session_id, box)
            for task in (reader, guard):
                if task is not None:
                    task.cancel()
                    with contextlib.suppress(BaseException):
                        await task
            if not box.gone:  # refused since, or the server stops
                with contextlib.suppress(Exception):
                    await ws.close(*(box.refused or SHUTTING_DOWN))

    @staticmethod
    async def _guard(box: Mailbox, refusal, every: float) -> None:
        while not box.closed:
            await asyncio.sleep(every)
            try:
                refused = await refusal()
            except Exception:  # the database is away: asked again at the next beat
                continue
            if refused is not None:
                box.refused = refused
                box.close()

    @staticmethod
    async def _read(ws: WebSocket, box: Mailbox) -> None:
        try:
            while True:
                message = await ws.receive()
                if message["type"] == "websocket.disconnect":
                    break
                try:
                    of = parse(message.get("text")).kind
                except BadMessage as exc:
                    of = exc.of
                if len(box.control) < MAX_ERRORS:
                    box.post(error_json(READ_ONLY, of), frame=False)
        except Exception:
            pass
        box.gone = True
        box.close()


class PostgresBus(LocalBus):
    """LocalBus, and PostgreSQL's LISTEN/NOTIFY to and from the other workers (see the module docstring)."""

    def __init__(self, conninfo: str) -> None:
        super().__init__()
        self.conninfo = conninfo
        self.me = secrets.token_hex(4)
        self.remote: dict[str, float] = {}   # session -> until when a watcher elsewhere wants it (monotonic)
        self.outbox: asyncio.Queue[tuple[str, str]] = asyncio.Queue(maxsize=OUTBOX)
        self.dropped = 0
        self.listening = asyncio.Event()
        self.tasks: list[asyncio.Task] = []

    async def start(self) -> None:
        self.tasks = [asyncio.create_task(self._listen()), asyncio.create_task(self._send()),
                      asyncio.create_task(self._beat())]
        with contextlib.suppress(asyncio.TimeoutError):  # a database that does not answer: the app starts anyway
            await asyncio.wait_for(self.listening.wait(), 10)

    async def stop(self) -> None:
        await super().stop()
        for task in self.tasks:
            task.cancel()
        for task in self.tasks:
            with contextlib.suppress(BaseException):
                await task

    def watched(self, session_id: str) -> bool:
        return session_id in self.local or self.remote.get(session_id, 0.0) > time.monotonic()

    def publish(self, session_id: str, message: str, frame: bool) -> None:
        self._deliver(session_id, message, frame)
        if self.remote.get(session_id, 0.0) > time.monotonic():
            payload = f"{self.me} {session_id} {'f' if frame else 'p'}{message}"
            if len(payload) > NOTIFY_MAX or len(payload.encode()) > NOTIFY_MAX:
                cut = payload.rfind(',"camera":')
                if not frame or cut < 0:
                    self.dropped += 1
                    return
                payload = payload[:cut] + "}"
            self._notify(FRAMES, payload)

    def subscribe(self, session_id: str) -> Mailbox:
        box = super().subscribe(session_id)
        self._notify(BEATS, f"{self.me} +{session_id}")  # at once, not at the next beat; "+": one joined
        return box

    def _notify(self, channel: str, payload: str) -> None:
        try:
            self.outbox.put_nowait((channel, payload))
        except asyncio.QueueFull:
            self.dropped += 1

    def heard(self, channel: str, payload: str) -> None:
        """One notification from a worker (this one's own are skipped: its watchers have them already)."""
        sender, _, rest = payload.partition(" ")
        if sender == self.me:
            return
        if channel == BEATS:
            now = time.monotonic()
            for name in rest.split():
                session_id = name.removeprefix("+")
                if name != session_id or self.remote.get(session_id, 0.0) <= now:
                    self.joined.add(session_id)
                self.remote[session_id] = now + 3 * BEAT_S
        elif channel == FRAMES:
            session_id, _, body = rest.partition(" ")
            if body:
                self._deliver(session_id, body[1:], body[0] == "f")

    async def _connect(self):
        import psycopg

        return await psycopg.AsyncConnection.connect(self.conninfo, autocommit=True)

    async def _listen(self) -> None:
        while True:
            try:
                async with await self._connect() as conn:
                    await conn.execute(f"LISTEN {FRAMES}")
                    await conn.execute(f"LISTEN {BEATS}")
                    self.listening.set()
                    async for note in conn.notifies():
                        self.heard(note.channel, note.payload)
            except asyncio.CancelledError:
                raise
            except Exception as exc:
                log.warning("watching: listening on PostgreSQL failed (%s); again in %g s", type(exc).__name__, RETRY_S)
            await asyncio.sleep(RETRY_S)

    async def _send(self) -> None:
        while True:
            try:
                async with await self._connect() as conn:
                    while True:
                        batch = [await self.outbox.get()]
                        while not self.outbox.empty() and len(batch) < 100:
                            batch.append(self.outbox.get_nowait())
                        async with conn.pipeline():
                            for channel, payload in batch:
                                await conn.execute("SELECT pg_notify(%s, %s)", (channel, payload))
            except asyncio.CancelledError:
                raise
            except Exception as exc:
                log.warning("watching: notifying on PostgreSQL failed (%s); again in %g s", type(exc).__name__, RETRY_S)
            await asyncio.sleep(RETRY_S)

    async def _beat(self) -> None:
        while True:
            await asyncio.sleep(BEAT_S)
            watched = list(self.local)
            for k in range(0, len(watched), 300):  # 300 ids of 16 characters: well inside a payload
                self._notify(BEATS, " ".join([self.me, *watched[k:k + 300]]))
            now = time.monotonic()
            for session_id in [s for s, until in self.remote.items() if until <= now]:
                del self.remote[session_id]


def bus_for(database_url: str) -> LocalBus:
    """The bus for this database: PostgresBus on PostgreSQL, LocalBus otherwise."""
    from sqlalchemy.engine import make_url

    url = make_url(database_url)
    if url.get_backend_name() != "postgresql":
        return LocalBus()
    return PostgresBus(url.set(drivername="postgresql").render_as_string(hide_password=False))
