"""The researcher's exports: tidy rows and spreadsheet-safe CSV.

`response_rows` and `participant_rows` are also what `coachlab report --database-url`
reads, so the analysis sees exactly what a CSV export holds.
"""

from __future__ import annotations

import csv
import hashlib
import io
from collections.abc import Iterable
from datetime import datetime

from sqlalchemy import select
from sqlalchemy.exc import SQLAlchemyError
from sqlalchemy.orm import Session

from server.db import make_engine, make_session_factory, read_only, sqlite_path
from server.models import Participant, Response, StudyMeta

RESPONSE_COLUMNS = [
    "participant_id", "platform", "condition", "prior_label", "phase", "episode", "step",
    "state_x", "state_y", "action", "next_x", "next_y", "value", "touched",
    "shown_at", "answered_at", "latency_ms", "trial_index",
]
PARTICIPANT_COLUMNS = [
    "participant_id", "platform", "worker_hash", "assignment_id", "hit_id", "study_id", "session_id",
    "condition", "prior_label", "status", "started_at", "completed_at", "completion_code", "n_responses",
]
FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")


def _time(value: datetime | None) -> str:
    return value.isoformat(timespec="milliseconds") if value is not None else ""


def worker_hash(worker_id: str | None, salt: str) -> str:
    """A stable pseudonym: the same worker gets the same hash within one database."""
    return hashlib.sha256(f"{salt}:{worker_id}".encode()).hexdigest()[:16] if worker_id else ""


def response_rows_from(session: Session) -> list[dict]:
    query = select(Response, Participant).join(Participant).order_by(Response.participant_id, Response.trial_index)
    rows = []
    for r, p in session.execute(query):
        rows.append({
            "participant_id": p.id, "platform": p.platform, "condition": r.condition, "prior_label": p.prior_label,
            "phase": r.phase, "episode": r.episode, "step": r.step, "state_x": r.state[0], "state_y": r.state[1],
            "action": r.action, "next_x": r.next_state[0], "next_y": r.next_state[1], "value": r.value,
            "touched": int(r.touched), "shown_at": _time(r.shown_at), "answered_at": _time(r.answered_at),
            "latency_ms": "" if r.client_ms is None else r.client_ms, "trial_index": r.trial_index,
        })
    return rows


def participant_rows_from(session: Session) -> list[dict]:
    salt = session.get(StudyMeta, "export_salt").value
    rows = []
    for p in session.scalars(select(Participant).order_by(Participant.started_at, Participant.id)):
        rows.append({
            "participant_id": p.id, "platform": p.platform, "worker_hash": worker_hash(p.worker_id, salt),
            "assignment_id": p.assignment_id or "", "hit_id": p.hit_id or "", "study_id": p.study_id or "",
            "session_id": p.session_id or "", "condition": p.condition, "prior_label": p.prior_label,
            "status": p.status, "started_at": _time(p.started_at), "completed_at": _time(p.completed_at),
            "completion_code": p.completion_code, "n_responses": p.n_responses,
        })
    return rows


class UnreadableDatabase(ValueError):
    """A database URL that names nothing to read; the message says why, in one line."""


def read_database(database_url: str, reader):
    """reader(session) on an existing database, read without a write lock; never creates a file."""
    try:
        path = sqlite_path(database_url)
    except (SQLAlchemyError, ValueError) as exc:
        raise UnreadableDatabase(f"cannot read the database {database_url}: {exc}") from None
    if path is not None and not path.exists():
        raise UnreadableDatabase(f"no database at {path}")
    try:
        engine = make_engine(database_url)
        try:
            with make_session_factory(read_only(engine))() as session, session.begin():
                return reader(session)
        finally:
            engine.dispose()
    except (SQLAlchemyError, ValueError) as exc:
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise UnreadableDatabase(f"cannot read the database {database_url}: {reason}") from None


def response_rows(*, database_url: str) -> list[dict]:
    return read_database(database_url, response_rows_from)


def participant_rows(*, database_url: str) -> list[dict]:
    return read_database(database_url, participant_rows_from)


def _safe(value):
    """Neutralise text a spreadsheet would run as a formula (numbers stay numbers)."""
    if isinstance(value, str) and value.startswith(FORMULA_STARTS):
        return "'" + value
    return value


def to_csv(rows: Iterable[dict], columns: list[str]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: _safe(row[k]) for k in columns})
    return buffer.getvalue()
