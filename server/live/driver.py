"""One driven live session: the deadline clock, the socket's reader and sender, the batches.

Tick n runs at start + n x 33.3 ms (not "sleep after the work"): the messages received
since the last tick are applied and one decision is taken. The frame goes to a one-slot
mailbox that the sender drains, so a slow page gets fewer frames and the robot never
waits for it; acks and errors queue apart and are never dropped. Only what is sent is
encoded: the frame's JSON and the camera's PNG are made by the sender as it sends them,
so the frames a slow page never gets cost nothing beyond the decision. Applied events, the
decisions taken and the counters go to the writer at once when something was applied
and otherwise once a second (which also renews the lease); a snapshot goes with them
every ten seconds and when the driver stops. Each feedback is acknowledged after its
batch is committed.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import time
from collections import deque

from starlette.websockets import WebSocket, WebSocketDisconnect, WebSocketDisconnected

from server.live import store
from server.live.messages import (
    DATABASE_UNAVAILABLE,
    DRIVEN,
    BadMessage,
    Close,
    ack_json,
    error_json,
    frame_json,
    parse,
    png_data_url,
    press_json,
)
from study.live import LiveSession

PERIOD = 1 / 30           # wall-clock seconds per tick
FLUSH_TICKS = 30          # a batch at least once a second
CHECKPOINT_TICKS = 300    # a snapshot every ten seconds of running
CAMERA_TICKS = 6          # the camera image at most every sixth frame (5 Hz)
PAUSED_FRAME_TICKS = 6    # a paused session's frame rate: 5 Hz
MAX_PER_TICK = 20         # messages one tick takes; more are refused
SKIP_AFTER = 5            # ticks behind after which the clock skips ahead instead of bursting
LEASE_SECONDS = 5.0
DRAIN_SECONDS = 0.1       # how long a stopping driver lets the acks already due go out

PAGE_GONE = (WebSocketDisconnect, WebSocketDisconnected)
"""What starlette raises once the page has gone: WebSocketDisconnect (code 1006) when a send fails
underneath (uvicorn's ClientDisconnected, an OSError, whichever of its protocols runs the socket), and
WebSocketDisconnected, a RuntimeError, on sending to or receiving from a socket already closed."""

log = logging.getLogger("coachlab.live")


class Driver:
    """The socket and the ticking of one session on this worker (see the module docstring)."""

    def __init__(self, runner, websocket: WebSocket, session_id: str):
        self.runner, self.ws, self.session_id = runner, websocket, session_id
        self.closing = False
        self.done = asyncio.Event()
        self.close_with: Close | None = None
        self.failed = False  # a batch failed: nothing more is stored
        # the session (run() binds it, once recovered) and what of it is not stored yet
        self.live: LiveSession | None = None
        self.seq = 0                   # the last applied event's number
        self.stored_step = 0           # the last decision stored
        self.actions: list[str] = []   # decisions taken since
        self.events: list = []         # (seq, outcome) applied since
        self.pending: set[asyncio.Future] = set()  # batches submitted, not committed yet
        self.ticks = self.since_flush = self.since_checkpoint = 0
        # the socket's two directions
        self.inbox: list = []                          # events received since the last tick
        self.control: deque[str] = deque()             # acks and errors, never dropped
        self.frame: tuple | None = None                # (Frame, camera label map or None), not yet sent
        self.camera_version, self.since_camera = None, CAMERA_TICKS
        self.wake = asyncio.Event()                    # something to send
        self.sent = asyncio.Event()                    # everything posted is sent
        self.sent.set()

    # ----------------------------------------------------------------- life
    async def run(self, live: LiveSession, seq: int, start: float) -> None:
        """Drive `live` (recovered, its last event numbered `seq`) with tick 1 at start + PERIOD, until stopped."""
        self.live, self.seq, self.stored_step = live, seq, live.step
        reader = asyncio.create_task(self._receive())
        sender = asyncio.create_task(self._send())
        try:
            self._post_frame(live.frame(), force=True)
            await self._ticks(start)
        finally:
            self.closing = True
            reader.cancel()
            with contextlib.suppress(Exception):
                await self._flush(final=True)
                await asyncio.gather(*self.pending, return_exceptions=True)
            await self._drain(sender)
            if self.close_with is not None:
                with contextlib.suppress(Exception):
                    await self.ws.close(*self.close_with)

    def stop(self, close: Close | None = None) -> None:
        """Stop ticking; close the socket with `close` (the first one given), or leave it to the page."""
        self.closing = True
        if close is not None and self.close_with is None:
            self.close_with = close

    async def _ticks(self, start: float) -> None:
        """Tick n at start + n x PERIOD, on time.monotonic(): the event loop's own clock (uvloop's) counts
        whole milliseconds, too coarse to measure lateness by; its timers fire within a millisecond
        of the deadline, either side, so lateness may be slightly negative."""
        n = 0
        while not self.closing:
            n += 1
            deadline = start + n * PERIOD
            wait = deadline - time.monotonic()
            if wait > 0:
                await asyncio.sleep(wait)
            late = time.monotonic() - deadline
            if late > SKIP_AFTER * PERIOD:  # fell far behind (a stalled machine): skip, never burst
                n += int(late / PERIOD)
                self.runner.stats.skipped += int(late / PERIOD)
            self.runner.stats.lateness.append(late)
            if not self.closing:
                self._tick()

    def _tick(self) -> None:
        live = self.live
        before = live.step
        events, self.inbox = self.inbox, []
        frame = live.tick(events)
        if live.step > before:
            self.actions.append(str(frame.action))
        applied = False
        for outcome in frame.outcomes:
            if outcome.status == "refused":
                self._post(error_json(outcome.detail, outcome.event.kind))
            elif outcome.status == "applied":
                self.seq += 1
                self.events.append((self.seq, outcome))
                applied = True
        self.ticks += 1
        self.since_flush += 1
        self.since_checkpoint += live.step > before
        if applied or self.since_flush >= FLUSH_TICKS:
            self._flush_soon()
        self.since_camera += 1
        if not live.paused or applied or self.ticks % PAUSED_FRAME_TICKS == 0:
            self._post_frame(frame)

    # -------------------------------------------------------------- storing
    def _batch(self, final: bool) -> store.Batch:
        live = self.live
        checkpoint = None
        if final or self.since_checkpoint >= CHECKPOINT_TICKS:
            checkpoint, self.since_checkpoint = (live.step, self.seq, live.snapshot()), 0
        counts = live.counts
        batch = store.Batch(self.session_id, self.runner.owner, self.events, self.stored_step + 1,
                            self.seq - len(self.events), "".join(self.actions),
                            {"step": live.step, "t": live.t, "paused": live.paused, "mode": live.mode,
                             "n_plus1": counts[1.0], "n_plus4": counts[4.0], "n_minus1": counts[-1.0],
                             "n_events": self.seq},
                            lease_seconds=None if final else LEASE_SECONDS, checkpoint=checkpoint)
        self.events, self.actions, self.stored_step, self.since_flush = [], [], live.step, 0
        return batch

    def _flush_soon(self) -> None:
        batch = self._batch(final=False)
        presses = [o for _, o in batch.events if o.event.kind == "feedback"]
        future = self.runner.writer.submit(batch)
        self.pending.add(future)
        future.add_done_callback(lambda f: self._committed(f, presses))

    def _committed(self, future: asyncio.Future, presses: list) -> None:
        self.pending.discard(future)
        exc = future.exception()
        if exc is None:
            for o in presses:
                self._post(ack_json(o.event.value, o.step, o.credit))
            if presses and self.runner.watch.watched(self.session_id):
                for o in presses:
                    self.runner.watch.publish(self.session_id, press_json(o.event.value, o.step, o.credited_step),
                                              frame=False)
            return
        self.failed = True
        self.stop(DRIVEN if isinstance(exc, store.LeaseLost) else DATABASE_UNAVAILABLE)

    async def _flush(self, final: bool) -> None:
        if self.live is not None and not self.failed:  # after a failed batch nothing more is stored
            await self.runner.writer.submit(self._batch(final))

    # --------------------------------------------------------------- socket
    def _post(self, message: str) -> None:
        self.control.append(message)
        self.sent.clear()
        self.wake.set()

    def _post_frame(self, frame, force: bool = False) -> None:
        """Put the newest frame in the mailbox (an unsent one is dropped, but not its camera image)."""
        camera = None
        if force or (self.since_camera >= CAMERA_TICKS and self.live.version != self.camera_version):
            camera = self.live.env.labels  # a fresh array per render, so it stays this view
            self.camera_version, self.since_camera = self.live.version, 0
        if self.frame is not None:
            self.runner.stats.dropped += 1
            camera = self.frame[1] if camera is None else camera
        self.frame = (frame, camera)
        self.sent.clear()
        self.wake.set()

    async def _send(self) -> None:
        try:
            while True:
                await self.wake.wait()
                self.wake.clear()
                while self.control or self.frame is not None:
                    if self.control:
                        message = self.control.popleft()
                    else:
                        (frame, camera), self.frame = self.frame, None
                        message = frame_json(frame, None if camera is None else
                                             png_data_url(self.live.env.camera.render(camera)))
                        self.runner.stats.frames += 1
                        if self.runner.watch.watched(self.session_id):
                            self._watched(frame, camera, message)
                    await self.ws.send_text(message)
                    self.runner.stats.bytes += len(message)
                self.sent.set()
        except PAGE_GONE:  # the reader sees it too
            self.closing = True
        except Exception:  # a bug: this socket is done all the same
            self.closing = True
            log.exception("live session %s: sending failed", self.session_id)

    def _watched(self, frame, camera, message: str) -> None:
        """The frame just sent to the page, to the session's watchers; with the camera image (the scene's now)
        when a watcher joined since the last frame, as a page gets one on connecting."""
        watch = self.runner.watch
        if watch.greet(self.session_id) and camera is None:
            message = frame_json(frame, png_data_url(self.live.env.camera.render(self.live.env.labels)))
        watch.publish(self.session_id, message, frame=True)

    async def _drain(self, sender: asyncio.Task) -> None:
        """Let the sender deliver the acks already due (at most DRAIN_SECONDS), then stop it."""
        self.frame = None
        if self.control:
            sent = asyncio.ensure_future(self.sent.wait())
            await asyncio.wait((sent, sender), timeout=DRAIN_SECONDS, return_when=asyncio.FIRST_COMPLETED)
            sent.cancel()
        sender.cancel()
        with contextlib.suppress(asyncio.CancelledError, Exception):
            await sender

    async def _receive(self) -> None:
        try:
            while not self.closing:
                message = await self.ws.receive()
                if message["type"] == "websocket.disconnect":
                    break
                try:
                    event = parse(message.get("text"))
                except BadMessage as exc:
                    self._post(error_json(str(exc), exc.of))
                    continue
                if len(self.inbox) >= MAX_PER_TICK:
                    self._post(error_json("too many messages", event.kind))
                    continue
                self.inbox.append(event)
        except PAGE_GONE:
            pass
        except Exception:
            log.exception("live session %s: receiving failed", self.session_id)
        finally:
            self.closing = True
