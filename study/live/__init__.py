"""Live training sessions: one seeded object that every driver shares (session.py), and replaying a log (replay.py)."""

from study.live.replay import Mismatch, replay
from study.live.session import FEEDBACK_VALUES, KINDS, MODES, Event, Frame, LiveSession, Outcome, Refused, seed_streams

__all__ = ["LiveSession", "Event", "Outcome", "Frame", "Refused", "seed_streams", "replay", "Mismatch",
           "KINDS", "FEEDBACK_VALUES", "MODES"]
