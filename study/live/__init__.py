"""Live training sessions: one seeded object every driver shares (session.py), what it takes and gives
back (events.py), and replaying a stored log (replay.py)."""

from study.live.events import (
           FEEDBACK_VALUES,
           KINDS,
           MODES,
           Event,
           Frame,
           Outcome,
           Refused,
)
from study.live.replay import Mismatch, replay
from study.live.session import LiveSession, seed_streams

__all__ = ["LiveSession", "Event", "Outcome", "Frame", "Refused", "seed_streams", "replay", "Mismatch",
           "KINDS", "FEEDBACK_VALUES", "MODES"]
