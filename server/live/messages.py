"""The live socket's messages as JSON text (docs/live.md): parsing what the page sends, writing frames.

`parse` turns one client message into a study.live Event or raises BadMessage with a
stable detail (not JSON, too large, unknown type, unexpected field); the values
themselves (a feedback of 1, 4 or -1, finite coordinates inside the arena, a known mode)
are the session's own checks, the same for every driver. `frame_json` writes a frame, with the camera image as a PNG
data URL when given. The codes the server closes the socket with are named here too, every one of them.
"""

from __future__ import annotations

import base64
import json
import struct
import zlib
from typing import NamedTuple

import numpy as np
import orjson

from study.live import Event, Frame
from study.robot.turtlebot import ACTIONS, DT

__all__ = ["BadMessage", "parse", "frame_json", "ack_json", "CREDITED", "press_json", "error_json", "png_data_url",
           "MAX_BYTES", "Close", "BAD_TOKEN", "FORBIDDEN", "NOT_YOUR_STUDY", "UNKNOWN_SESSION", "DRIVEN", "FULL",
           "DATABASE_UNAVAILABLE", "SHUTTING_DOWN", "READ_ONLY"]

MAX_BYTES = 512
FIELDS = {"feedback": {"value"}, "pause": set(), "resume": set(), "place_ball": {"x", "y"}, "remove_ball": set(),
          "place_cylinder": {"x", "y"}, "remove_cylinder": set(), "reset_robot": set(), "mode": {"mode"}}


class Close(NamedTuple):
    """A code and reason the server closes the socket with (docs/live.md, the socket's closes)."""

    code: int
    reason: str


BAD_TOKEN = Close(4401, "missing or invalid token")
FORBIDDEN = 4403
"""The token is someone else's: another study's participant's, or another participant's (the reason says which)."""
NOT_YOUR_STUDY = Close(4403, "this token may not see this study")
"""The watch socket's: a collaborator token of other studies (a session of no study: the admin's alone)."""
UNKNOWN_SESSION = Close(4404, "unknown live session")
DRIVEN = Close(4409, "session already driven from another connection")
FULL = Close(4503, "too many live sessions")
"""This worker already ticks COACHLAB_LIVE_MAX_SESSIONS sessions."""
DATABASE_UNAVAILABLE = Close(1011, "database unavailable")
"""Recovering the session or committing a batch failed; nothing acknowledged is lost."""
SHUTTING_DOWN = Close(1001, "server shutting down")
"""The worker stops (its lifespan ends) with a socket still open: the driver stores its last batch, then closes.
Under uvicorn the page sees 1012 instead: uvicorn closes every socket itself before the lifespan ends."""


class BadMessage(ValueError):
    """A message the socket refuses before the session sees it; str() is the stable detail, `of` its type
    (None when it could not be read as one of the protocol's messages)."""

    def __init__(self, detail: str, of: str | None = None):
        super().__init__(detail)
        self.of = of


def parse(text: str | None) -> Event:
    """One client message (a JSON text frame; None for a binary one) as an Event."""
    if text is None:
        raise BadMessage("message is not JSON")
    if len(text) > MAX_BYTES or len(text.encode()) > MAX_BYTES:
        raise BadMessage("message too large")
    try:
        msg = json.loads(text)
    except ValueError:
        raise BadMessage("message is not JSON") from None
    kind = msg.get("type") if isinstance(msg, dict) else None
    if not isinstance(kind, str) or kind not in FIELDS:
        raise BadMessage("unknown message type")
    if set(msg) - {"type"} - FIELDS[kind]:
        raise BadMessage("unexpected field", kind)
    return Event(kind, value=msg.get("value"), x=msg.get("x"), y=msg.get("y"), mode=msg.get("mode"))


def _xy(p) -> dict | None:
    return None if p is None else {"x": round(float(p[0]), 4), "y": round(float(p[1]), 4)}


def frame_json(frame: Frame, camera: str | None = None) -> str:
    """A frame as compact JSON (orjson: 7.7 us per frame against 11.0 us for the f-string written by hand before,
    docs/notebook/live.md). Numbers are rounded as Python floats (`round(float(v), digits)`),
    so a numpy scalar is written as the same plain number, and numpy's rounding of a tuple, which costs more
    than the whole frame, is never used."""
    x, y, heading = frame.robot
    message = {"type": "frame", "step": int(frame.step), "t": round(float(frame.t), 3),
               "robot": {"x": round(float(x), 4), "y": round(float(y), 4), "heading": round(float(heading), 4)},
               "ball": _xy(frame.ball), "cylinder": _xy(frame.cylinder),
               "action": None if frame.action is None else ACTIONS[frame.action],
               "probs": [round(float(p), 4) for p in frame.probs], "paused": bool(frame.paused), "mode": frame.mode}
    if camera is not None:
        message["camera"] = camera
    return orjson.dumps(message).decode()


CREDITED = ("driving forward", "backing up", "turning right", "turning left", "standing still")
"""How the page names each action (ACTIONS' order) when it says what a press was credited to."""


def ack_json(value: float, step: int, credit=None) -> str:
    """An acknowledged press; with the learner's Credit (study.agents.feedback) naming the decision credited,
    also `credited`: {"action": words, "seconds": how long before the press landed} (the page's indicator)."""
    message = {"type": "ack", "value": int(value), "step": int(step)}
    if credit is not None and credit.action is not None and credit.back is not None:
        message["credited"] = {"action": CREDITED[credit.action], "seconds": round(float(credit.back) * DT, 2)}
    return orjson.dumps(message).decode()


def press_json(value: float, step: int, credited_step: int | None) -> str:
    """A press as its watchers hear of it (the watch socket's): the value, the step it was applied at, its credit."""
    return orjson.dumps({"type": "press", "value": int(value), "step": int(step),
                         "credited_step": None if credited_step is None else int(credited_step)}).decode()


READ_ONLY = "watching is read-only"
"""The error frame's detail for anything a watcher sends."""


def error_json(detail: str, of: str | None) -> str:
    """An error frame: the stable detail and the type of the message it answers (None: unreadable)."""
    return orjson.dumps({"type": "error", "detail": detail, "of": of}).decode()


def _chunk(tag: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))


def png_data_url(image: np.ndarray) -> str:
    """An (H, W, 3) uint8 image as a data:image/png;base64 URL (8-bit RGB, no filtering: flat colours pack well,
    already at zlib's fastest level, which a worker sending a few images a second per session can afford best).

    Written by hand, not Pillow's encoder: on the camera's images Pillow took 150 us per image at this zlib
    level (212 us at its default) against 49 us here, for the same decoded pixels (tests/bench/bench_messages.py,
    docs/notebook/live.md); the image is three chunks and one zlib call."""
    h, w, _ = image.shape
    rows = np.concatenate([np.zeros((h, 1), np.uint8), image.reshape(h, w * 3)], axis=1)  # filter byte 0 per row
    png = (b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
           + _chunk(b"IDAT", zlib.compress(rows.tobytes(), 1)) + _chunk(b"IEND", b""))
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")
