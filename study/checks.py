"""Checks for settings dataclasses (their __post_init__): a ValueError that names the field."""

from __future__ import annotations

import math

__all__ = ["check_range", "check_choice"]


def check_range(name: str, value, low: float, high: float = math.inf, *, above_low: bool = False,
                integer: bool = False) -> None:
    """Refuse a value that is not a finite number in [low, high] (or (low, high] with above_low)."""
    number = isinstance(value, int) if integer else isinstance(value, (int, float))
    ok = (number and not isinstance(value, bool) and math.isfinite(value)
          and (value > low if above_low else value >= low) and value <= high)
    if not ok:
        kind = "an integer" if integer else "a number"
        bounds = f"{'more than' if above_low else 'at least'} {low:g}" + (f" and at most {high:g}" if high < math.inf else "")
        raise ValueError(f"{name} must be {kind} {bounds}, not {value!r}")


def check_choice(name: str, value, choices) -> None:
    if value not in choices:
        raise ValueError(f"unknown {name} {value!r}; known: {', '.join(choices)}")
