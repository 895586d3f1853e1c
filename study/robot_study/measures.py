"""What a participant's presses say: counts, rate, differential (double) presses, tapering.

A press is a stored feedback event: its value (+1, +4, -1) and the step (decision) it
was applied at; its time is step x dt, the session's simulated clock, which runs only
while the robot runs (so a pause does not dilute the rate).

- Rate: presses per minute of training time (the budget).
- Differential feedback: the paper's trainer pressed twice for a new right action. Presses
  of the same value less than `DOUBLE_GAP` apart form one gesture; the share of double
  presses is the share of gestures made of two or more presses.
- Tapering (the paper's diminishing returns): presses per minute in equal consecutive bins
  of about `bin_seconds` of training time, and the least-squares slope of that rate over the bins' middles (presses
  per minute, per minute of training; negative: the person pressed less as training went on).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["DOUBLE_GAP", "BIN_SECONDS", "FeedbackSummary", "summarize"]

DOUBLE_GAP = 0.5
"""Seconds within which a second press of the same value makes a double press."""
BIN_SECONDS = 15.0
"""About how wide the bins of the rate over time are (the training curve's default spacing)."""


@dataclass(frozen=True)
class FeedbackSummary:
    plus1: int
    plus4: int
    minus1: int
    per_minute: float
    """All presses per minute of training time."""
    double_share: float | None
    """Share of gestures that were double (or longer) presses; None without presses."""
    bins: tuple[float, ...]
    """Presses per minute in each bin of training time, in order."""
    trend: float | None
    """Slope of `bins` over time, presses/min per min; None with fewer than two bins."""

    @property
    def total(self) -> int:
        return self.plus1 + self.plus4 + self.minus1


def summarize(presses: Sequence[tuple[int, float]], *, dt: float, limit_step: int,
              bin_seconds: float = BIN_SECONDS) -> FeedbackSummary:
    """`presses`: (step, value) in the order given, those after `limit_step` left out."""
    presses = [(s, float(v)) for s, v in presses if s <= limit_step]
    values = [v for _, v in presses]
    seconds = limit_step * dt
    gestures = doubles = 0
    run = 0
    for i, (step, value) in enumerate(presses):
        joined = i > 0 and value == presses[i - 1][1] and (step - presses[i - 1][0]) * dt < DOUBLE_GAP
        if not joined:
            gestures += 1
            run = 1
        else:
            run += 1
            doubles += run == 2
    n_bins = max(1, round(seconds / bin_seconds))  # equal bins of about bin_seconds over the whole budget
    edges = np.linspace(0.0, seconds, n_bins + 1)
    counts = np.histogram([s * dt for s, _ in presses], bins=edges)[0]
    width = seconds / n_bins
    bins = tuple(float(c / width * 60.0) for c in counts)
    trend = None
    if n_bins >= 2:
        middles = (edges[:-1] + width / 2) / 60.0
        trend = float(np.polyfit(middles, np.asarray(bins), 1)[0])
    return FeedbackSummary(plus1=values.count(1.0), plus4=values.count(4.0), minus1=values.count(-1.0),
                           per_minute=len(presses) / seconds * 60.0 if seconds > 0 else 0.0,
                           double_share=doubles / gestures if gestures else None, bins=bins, trend=trend)
