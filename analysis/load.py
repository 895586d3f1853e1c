"""Exported dog-study rows to the one number per participant that the paper analyses.

The paper's measure is each participant's feedback on one trial (by default the
first step of the final training episode). Rows come from `responses.csv` /
`participants.csv` (or the same rows read from the database) and are checked
against the study's facts (`analysis.facts`: its conditions, slider range and final
episode) before anything is computed: a missing column, a value outside the slider's
range, or a condition left without participants raises `DataError` with a one-line
reason. Only one cohort is analysed (live by default): pilot and synthetic
participants are counted and left out.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from analysis.facts import DataError, StudyFacts, infer_facts, read_facts

RESPONSE_COLUMNS = ("participant_id", "condition", "phase", "episode", "step", "value")
PARTICIPANT_COLUMNS = ("participant_id", "status")
STUDY_JSON = "study.json"

__all__ = ["DataError", "Measure", "Sample", "StudyFacts", "load_csv", "measure_sample", "participant_status", "read_csv"]


@dataclass(frozen=True)
class Measure:
    """Which trial is the measure: the paper uses training episode 3, step 0."""

    episode: int = 3
    step: int = 0
    phase: str = "training"


@dataclass(frozen=True)
class Sample:
    """The measure per condition, in the study's order (that of `values`), ready for `analysis.stats`."""

    measure: Measure
    values: Mapping[str, np.ndarray]
    participants: Mapping[str, tuple[str, ...]]
    status: str | None = None
    """The participant status kept (e.g. "completed"); None when status was unknown or ignored."""
    excluded: int = 0
    """Participants with an answer for the trial who were dropped by the status filter."""
    alternatives: Mapping[str, str] = field(default_factory=dict)
    """The planned signed-rank alternative per condition (two-sided where absent)."""
    cohort: str | None = None
    """The cohort kept (e.g. "live"); None when the rows carry no cohort or every cohort was kept."""
    left_out: Mapping[str, int] = field(default_factory=dict)
    """Participants with an answer for the trial in each other cohort, left out."""

    @property
    def conditions(self) -> tuple[str, ...]:
        return tuple(self.values)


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


def require_columns(rows: list[Mapping[str, Any]], columns: Iterable[str], source: str) -> None:
    if not rows:
        raise DataError(f"{source}: no rows")
    present = set(rows[0].keys())
    missing = [c for c in columns if c not in present]
    if missing:
        raise DataError(f"{source}: missing column {', '.join(repr(c) for c in missing)}")


def text_cell(cell: Any) -> str:
    """A cell as text, without a spreadsheet-neutralising leading apostrophe."""
    text = "" if cell is None else str(cell).strip()
    return text[1:] if text.startswith("'") else text


def number_cell(cell: Any, column: str, where: str) -> float:
    if isinstance(cell, (int, float)) and not isinstance(cell, bool):
        value = float(cell)
    else:
        try:
            value = float(text_cell(cell))
        except ValueError:
            raise DataError(f"{where}: {column} {cell!r} is not a number") from None
    if not math.isfinite(value):
        raise DataError(f"{where}: {column} {cell!r} is not a finite number")
    return value


def integer_cell(cell: Any, column: str, where: str) -> int:
    value = number_cell(cell, column, where)
    if value != int(value):
        raise DataError(f"{where}: {column} {cell!r} is not a whole number")
    return int(value)


def participant_status(rows: list[Mapping[str, Any]], source: str = "participants.csv") -> dict[str, str]:
    """participant_id -> status (e.g. "completed", "active", "abandoned")."""
    require_columns(rows, PARTICIPANT_COLUMNS, source)
    return {text_cell(r["participant_id"]): text_cell(r["status"]) for r in rows}


def measure_sample(
    responses: list[Mapping[str, Any]],
    *,
    facts: StudyFacts | None = None,
    measure: Measure | None = None,
    statuses: Mapping[str, str] | None = None,
    keep_status: str | None = "completed",
    keep_cohort: str | None = "live",
    source: str = "responses.csv",
    first_line: int = 2,
) -> Sample:
    """Validate every response row and pick each participant's answer for `measure`.

    `facts` (None: inferred from the rows) give the conditions, the slider range and the
    default measure. `statuses` (from `participant_status`) enables the status filter;
    `keep_status` None keeps every participant; `keep_cohort` None keeps every cohort.
    `first_line` numbers rows in messages (2 for a CSV with a header, as a spreadsheet shows it).
    """
    require_columns(responses, RESPONSE_COLUMNS, source)
    facts = facts or infer_facts(responses, text_cell, integer_cell)
    measure = measure or Measure(episode=facts.final_episode, step=facts.first_step)
    has_cohort = "cohort" in responses[0]
    chosen: dict[str, tuple[str, float, str]] = {}
    for index, row in enumerate(responses):
        where = f"{source} line {index + first_line}"
        value = number_cell(row["value"], "value", where)
        low, high = facts.slider_min, facts.slider_max
        if not low <= value <= high:
            raise DataError(f"{where}: value {value:g} outside [{low:g}, {high:g}]")
        if text_cell(row["phase"]) != measure.phase:
            continue
        if integer_cell(row["episode"], "episode", where) != measure.episode:
            continue
        if integer_cell(row["step"], "step", where) != measure.step:
            continue
        condition = text_cell(row["condition"])
        if condition not in facts.conditions:
            raise DataError(f"{where}: unknown condition {condition!r} (expected {', '.join(facts.conditions)})")
        pid = text_cell(row["participant_id"])
        if pid in chosen and chosen[pid][1] != value:
            raise DataError(f"{where}: participant {pid} has two different answers for the measured trial")
        chosen[pid] = (condition, value, text_cell(row["cohort"]) if has_cohort else "")

    use_status = statuses is not None and keep_status is not None
    use_cohort = has_cohort and keep_cohort is not None
    excluded = 0
    left_out: dict[str, int] = {}
    values: dict[str, list[float]] = {c: [] for c in facts.conditions}
    ids: dict[str, list[str]] = {c: [] for c in facts.conditions}
    for pid, (condition, value, cohort) in chosen.items():
        if use_cohort and cohort != keep_cohort:
            left_out[cohort] = left_out.get(cohort, 0) + 1
            continue
        if use_status and statuses.get(pid) != keep_status:
            excluded += 1
            continue
        values[condition].append(value)
        ids[condition].append(pid)

    trial = f"{measure.phase} episode {measure.episode} step {measure.step}"
    kept = " ".join(filter(None, [keep_status if use_status else "", keep_cohort if use_cohort else ""]))
    for condition in facts.conditions:
        if not values[condition]:
            raise DataError(f"no {kept + ' ' if kept else ''}participant in condition {condition!r} answered {trial}")
    return Sample(
        measure=measure,
        values={c: np.asarray(values[c], dtype=float) for c in facts.conditions},
        participants={c: tuple(ids[c]) for c in facts.conditions},
        status=keep_status if use_status else None,
        excluded=excluded,
        alternatives={c: facts.alternative(c) for c in facts.conditions},
        cohort=keep_cohort if use_cohort else None,
        left_out=dict(sorted(left_out.items())),
    )


def load_csv(
    responses_csv: str | Path,
    participants_csv: str | Path | None = None,
    *,
    study_json: str | Path | None = None,
    measure: Measure | None = None,
    keep_status: str | None = "completed",
    keep_cohort: str | None = "live",
) -> Sample:
    """`responses.csv` (and optionally `participants.csv`) to a validated Sample.

    The facts come from `study_json`, else from the `study.json` beside `responses_csv`,
    else they are inferred from the rows."""
    responses = read_csv(responses_csv)
    beside = Path(responses_csv).with_name(STUDY_JSON)
    path = study_json if study_json is not None else (beside if beside.exists() else None)
    facts = read_facts(path) if path is not None else None
    statuses = None
    if participants_csv is not None:
        statuses = participant_status(read_csv(participants_csv), Path(participants_csv).name)
    return measure_sample(responses, facts=facts, measure=measure, statuses=statuses, keep_status=keep_status,
                          keep_cohort=keep_cohort, source=Path(responses_csv).name)
