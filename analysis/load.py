"""Exported dog-study rows to the one number per participant that the paper analyses.

The paper's measure is each participant's feedback on one trial (by default the
first step of the final training episode). Rows come from `responses.csv` /
`participants.csv` (or the same rows read from the database) and are checked
before anything is computed: a missing column, a value outside [-50, 50], or a
condition left without participants raises `DataError` with a one-line reason.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

CONDITIONS = ("improving", "steady", "degrading")
RESPONSE_COLUMNS = ("participant_id", "condition", "phase", "episode", "step", "value")
PARTICIPANT_COLUMNS = ("participant_id", "status")
VALUE_RANGE = (-50.0, 50.0)


class DataError(ValueError):
    """Input rows that cannot be analysed; the message is one line naming the cause."""


@dataclass(frozen=True)
class Measure:
    """Which trial is the measure: the paper uses training episode 3, step 0."""

    episode: int = 3
    step: int = 0
    phase: str = "training"


@dataclass(frozen=True)
class Sample:
    """The measure per condition, in `CONDITIONS` order, ready for `analysis.stats`."""

    measure: Measure
    values: Mapping[str, np.ndarray]
    participants: Mapping[str, tuple[str, ...]]
    status: str | None = None
    """The participant status kept (e.g. "completed"); None when status was unknown or ignored."""
    excluded: int = 0
    """Participants with an answer for the trial who were dropped by the status filter."""


def read_csv(path: str | Path) -> list[dict[str, str]]:
    """All rows of a CSV file as dicts; a missing or headerless file is a DataError."""
    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8-sig") as handle:
            reader = csv.DictReader(handle)
            if not reader.fieldnames:
                raise DataError(f"{path.name}: empty file, no header row")
            return [dict(row) for row in reader]
    except FileNotFoundError:
        raise DataError(f"{path}: no such file") from None
    except UnicodeDecodeError:
        raise DataError(f"{path.name}: not a UTF-8 text file") from None


def _require_columns(rows: list[Mapping[str, Any]], columns: Iterable[str], source: str) -> None:
    if not rows:
        raise DataError(f"{source}: no rows")
    present = set(rows[0].keys())
    missing = [c for c in columns if c not in present]
    if missing:
        raise DataError(f"{source}: missing column {', '.join(repr(c) for c in missing)}")


def _text(cell: Any) -> str:
    """A cell as text, without a spreadsheet-neutralising leading apostrophe."""
    text = "" if cell is None else str(cell).strip()
    return text[1:] if text.startswith("'") else text


def _number(cell: Any, column: str, where: str) -> float:
    if isinstance(cell, (int, float)) and not isinstance(cell, bool):
        value = float(cell)
    else:
        try:
            value = float(_text(cell))
        except ValueError:
            raise DataError(f"{where}: {column} {cell!r} is not a number") from None
    if not math.isfinite(value):
        raise DataError(f"{where}: {column} {cell!r} is not a finite number")
    return value


def _integer(cell: Any, column: str, where: str) -> int:
    value = _number(cell, column, where)
    if value != int(value):
        raise DataError(f"{where}: {column} {cell!r} is not a whole number")
    return int(value)


def participant_status(rows: list[Mapping[str, Any]], source: str = "participants.csv") -> dict[str, str]:
    """participant_id -> status (e.g. "completed", "active", "abandoned")."""
    _require_columns(rows, PARTICIPANT_COLUMNS, source)
    return {_text(r["participant_id"]): _text(r["status"]) for r in rows}


def measure_sample(
    responses: list[Mapping[str, Any]],
    *,
    measure: Measure = Measure(),
    statuses: Mapping[str, str] | None = None,
    keep_status: str | None = "completed",
    source: str = "responses.csv",
    first_line: int = 2,
) -> Sample:
    """Validate every response row and pick each participant's answer for `measure`.

    `statuses` (from `participant_status`) enables the status filter; `keep_status`
    None keeps every participant. `first_line` numbers rows in messages (2 for a
    CSV with a header, as a spreadsheet shows it).
    """
    _require_columns(responses, RESPONSE_COLUMNS, source)
    chosen: dict[str, tuple[str, float]] = {}
    for index, row in enumerate(responses):
        where = f"{source} line {index + first_line}"
        value = _number(row["value"], "value", where)
        low, high = VALUE_RANGE
        if not low <= value <= high:
            raise DataError(f"{where}: value {value:g} outside [{low:g}, {high:g}]")
        if _text(row["phase"]) != measure.phase:
            continue
        if _integer(row["episode"], "episode", where) != measure.episode:
            continue
        if _integer(row["step"], "step", where) != measure.step:
            continue
        condition = _text(row["condition"])
        if condition not in CONDITIONS:
            raise DataError(f"{where}: unknown condition {condition!r} (expected {', '.join(CONDITIONS)})")
        pid = _text(row["participant_id"])
        if pid in chosen and chosen[pid][1] != value:
            raise DataError(f"{where}: participant {pid} has two different answers for the measured trial")
        chosen[pid] = (condition, value)

    use_status = statuses is not None and keep_status is not None
    excluded = 0
    values: dict[str, list[float]] = {c: [] for c in CONDITIONS}
    ids: dict[str, list[str]] = {c: [] for c in CONDITIONS}
    for pid, (condition, value) in chosen.items():
        if use_status and statuses.get(pid) != keep_status:
            excluded += 1
            continue
        values[condition].append(value)
        ids[condition].append(pid)

    trial = f"{measure.phase} episode {measure.episode} step {measure.step}"
    kept = f"{keep_status} " if use_status else ""
    for condition in CONDITIONS:
        if not values[condition]:
            raise DataError(f"no {kept}participant in condition {condition!r} answered {trial}")
    return Sample(
        measure=measure,
        values={c: np.asarray(values[c], dtype=float) for c in CONDITIONS},
        participants={c: tuple(ids[c]) for c in CONDITIONS},
        status=keep_status if use_status else None,
        excluded=excluded,
    )


def load_csv(
    responses_csv: str | Path,
    participants_csv: str | Path | None = None,
    *,
    measure: Measure = Measure(),
    keep_status: str | None = "completed",
) -> Sample:
    """`responses.csv` (and optionally `participants.csv`) to a validated Sample."""
    responses = read_csv(responses_csv)
    statuses = None
    if participants_csv is not None:
        statuses = participant_status(read_csv(participants_csv), Path(participants_csv).name)
    return measure_sample(responses, measure=measure, statuses=statuses,
                          keep_status=keep_status, source=Path(responses_csv).name)
