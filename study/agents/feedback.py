"""Feedback as the real-time learners take it, and what they report doing with it.

Both learners' `learn(presses, now)` take the presses that arrived during the step that
just ran as (time, value) pairs and return a `Credit` (or None when no press arrived),
so a log of a live session can say where each press went without re-deriving it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

__all__ = ["Press", "Credit", "flush_subnormal"]

TINY = np.finfo(float).tiny


class Press(NamedTuple):
    """One press: when it landed (simulated seconds) and its value (+1, +4, -1)."""

    t: float
    value: float


@dataclass(frozen=True)
class Credit:
    """What one step's feedback did to the learner."""

    feedback: float
    """The step's presses summed (reward aggregation)."""
    back: int | None
    """How many decisions before the step just run the credited decision lies (COACH: d;
    TAMER: the decision with the largest share); None when there was none to credit."""
    probs: tuple[float, ...] | None
    """The policy's action probabilities at that decision, before this update."""
    trace: float | None = None
    """COACH: the decay of the eligibility trace used (0.95 or 0.9999); TAMER: None."""
    shares: tuple[tuple[int, float], ...] = ()
    """TAMER: (decisions back, share of the delay density) for every decision credited."""
    action: int | None = None
    """The action of the decision credited (`back`), which a page can show the person; None: not reported."""


def flush_subnormal(a: np.ndarray) -> None:
    """Set entries below the smallest normal float to zero, in place: decaying traces
    otherwise sink into subnormals, whose arithmetic costs several times more."""
    np.putmask(a, np.abs(a) < TINY, 0.0)
