"""What a live session takes (Event) and gives back (Outcome of each event, Frame after each tick)."""

from __future__ import annotations

from dataclasses import dataclass, field

from study.agents.feedback import Credit

__all__ = ["Event", "Outcome", "Frame", "Refused", "KINDS", "FEEDBACK_VALUES", "MODES"]

KINDS = ("feedback", "pause", "resume", "place_ball", "remove_ball", "place_cylinder", "remove_cylinder",
         "reset_robot", "mode")
FEEDBACK_VALUES = (1.0, 4.0, -1.0)
MODES = ("train", "test")


class Refused(ValueError):
    """An event the session will not apply; the message is a stable detail string."""


@dataclass(frozen=True)
class Event:
    """One change a trainer asks for: `kind` is a message type of the live protocol."""

    kind: str
    value: float | None = None
    """feedback: +1, +4 or -1."""
    x: float | None = None
    y: float | None = None
    """place_ball / place_cylinder: where, in metres."""
    mode: str | None = None
    """mode: "train" or "test"."""
    t: float | None = None
    """feedback: when the press landed (simulated s); None: when the session takes it."""


@dataclass
class Outcome:
    """What became of one event: applied, ignored (it would change nothing) or refused."""

    event: Event
    step: int
    """The session's step when it was applied (feedback: the decision it was applied to)."""
    status: str = "applied"
    detail: str | None = None
    credit: Credit | None = None
    """feedback: what the learner did with it."""
    pose: tuple[float, float, float] | None = None
    """reset_robot: where the robot was put."""

    @property
    def credited_step(self) -> int | None:
        """feedback: the decision the press was credited to (None: nothing to credit yet)."""
        back = self.credit.back if self.credit is not None else None
        return None if back is None else self.step - back


@dataclass(frozen=True)
class Frame:
    """The session after a tick, as the page draws it."""

    step: int
    t: float
    robot: tuple[float, float, float]
    ball: tuple[float, float] | None
    cylinder: tuple[float, float] | None
    action: int | None
    """The action of decision `step`; None while paused or before the first decision."""
    probs: tuple[float, ...]
    paused: bool
    mode: str
    outcomes: tuple[Outcome, ...] = field(default=())
