"""Exported dog-study rows to each participant's answers to every trial, in the order shown.

`coachlab report` analyses one trial per participant (`analysis.load`); the feedback
models (`analysis.dog.feedback_models`) read all of them: where the dog was, where it went, the
value and whether the slider was touched. Rows are checked as `analysis.load` checks
them: a missing column or a bad cell raises `DataError` with a one-line reason.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Collection, Mapping

import numpy as np

from analysis.facts import PAPER_SLIDER
from analysis.load import (
    DataError,
    integer_cell,
    number_cell,
    require_columns,
    text_cell,
)

TRIAL_COLUMNS = ("participant_id", "condition", "prior_label", "phase", "episode", "step",
                 "state_x", "state_y", "next_x", "next_y", "value", "touched")
PHASE_ORDER = {"tutorial": 0, "training": 1}


@dataclass(frozen=True)
class ParticipantTrials:
    """One participant's answers, tutorial first, in the order the trials were shown."""

    participant_id: str
    condition: str
    prior_label: str
    phase: tuple[str, ...]
    state: np.ndarray
    """(T, 2) cell (x, y) the dog moved from."""
    next_state: np.ndarray
    """(T, 2) cell it moved to."""
    value: np.ndarray
    touched: np.ndarray
    """False where the slider was left at its start (the value is then 0)."""


def _flag(cell: Any, where: str) -> bool:
    text = text_cell(cell).lower()
    if text in ("1", "true", "1.0"):
        return True
    if text in ("0", "false", "0.0"):
        return False
    raise DataError(f"{where}: touched {cell!r} is not 0 or 1")


def participant_trials(responses: list[Mapping[str, Any]], *, keep: Collection[str] | None = None,
                       source: str = "responses.csv", first_line: int = 2,
                       value_range: tuple[float, float] = PAPER_SLIDER) -> list[ParticipantTrials]:
    """Every answer of every participant in `keep` (all when None), grouped per participant.

    Order within a participant: `trial_index` where the export has it, else phase
    (tutorial first), episode, step.
    """
    require_columns(responses, TRIAL_COLUMNS, source)
    grouped: dict[str, list[tuple[tuple, dict]]] = {}
    for index, row in enumerate(responses):
        where = f"{source} line {index + first_line}"
        pid = text_cell(row["participant_id"])
        if keep is not None and pid not in keep:
            continue
        value = number_cell(row["value"], "value", where)
        low, high = value_range
        if not low <= value <= high:
            raise DataError(f"{where}: value {value:g} outside [{low:g}, {high:g}]")
        phase = text_cell(row["phase"])
        if phase not in PHASE_ORDER:
            raise DataError(f"{where}: unknown phase {phase!r} (expected tutorial or training)")
        episode, step = integer_cell(row["episode"], "episode", where), integer_cell(row["step"], "step", where)
        order = (integer_cell(row["trial_index"], "trial_index", where),) if text_cell(row.get("trial_index")) \
            else (PHASE_ORDER[phase], episode, step)
        grouped.setdefault(pid, []).append((order, {
            "condition": text_cell(row["condition"]), "prior_label": text_cell(row["prior_label"]), "phase": phase,
            "state": [integer_cell(row[c], c, where) for c in ("state_x", "state_y")],
            "next": [integer_cell(row[c], c, where) for c in ("next_x", "next_y")],
            "value": value, "touched": _flag(row["touched"], where)}))
    out = []
    for pid, items in grouped.items():
        rows = [r for _, r in sorted(items, key=lambda item: item[0])]
        conditions = {r["condition"] for r in rows}
        if len(conditions) > 1:
            raise DataError(f"{source}: participant {pid} appears in conditions {', '.join(sorted(conditions))}")
        out.append(ParticipantTrials(
            participant_id=pid, condition=rows[0]["condition"], prior_label=rows[0]["prior_label"],
            phase=tuple(r["phase"] for r in rows),
            state=np.array([r["state"] for r in rows], dtype=int).reshape(-1, 2),
            next_state=np.array([r["next"] for r in rows], dtype=int).reshape(-1, 2),
            value=np.array([r["value"] for r in rows], dtype=float),
            touched=np.array([r["touched"] for r in rows], dtype=bool)))
    return out
