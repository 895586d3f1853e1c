"""The audit log: every action that changes a study or takes data out of it, by API or CLI, with who and when.

`record` is called inside the transaction of the change itself, so a change and its entry are
stored together or not at all; an export's entry is committed before its data is read, so no
data leaves without its entry.
"""

from __future__ import annotations

import getpass
from collections.abc import Iterable

from sqlalchemy import select
from sqlalchemy.orm import Session

from server.console.tables import AuditEntry
from server.core.db import utcnow
from server.core.export import iso_time

COLUMNS = ["id", "at", "actor", "action", "study", "detail"]
STATUS_ACTIONS = {"open": "open", "paused": "pause", "closed": "close"}
"""A study's new status -> the action that set it."""


def cli_actor() -> str:
    """A command's actor: the user who ran it."""
    try:
        user = getpass.getuser()
    except Exception:  # no user name in this environment (a container without a passwd entry)
        user = "unknown"
    return f"cli {user}"


def record(*, session: Session, actor: str, action: str, study: str | None, **detail) -> None:
    session.add(AuditEntry(at=utcnow(), actor=actor, action=action, study=study, detail=detail))
    session.flush()


def record_many(*, session: Session, actor: str, action: str, studies: Iterable[str], **detail) -> None:
    for slug in studies:
        record(session=session, actor=actor, action=action, study=slug, **detail)


def entries(*, session: Session, study: str) -> list[dict]:
    """The study's entries, oldest first."""
    rows = session.scalars(select(AuditEntry).where(AuditEntry.study == study).order_by(AuditEntry.id))
    return [{"id": e.id, "at": e.at, "actor": e.actor, "action": e.action, "study": e.study, "detail": e.detail}
            for e in rows]


def csv_rows(*, session: Session, study: str) -> list[dict]:
    """The study's entries as the export's audit.csv rows (times ISO 8601, detail as JSON)."""
    import json

    return [{**e, "at": iso_time(e["at"]), "detail": json.dumps(e["detail"], sort_keys=True)}
            for e in entries(session=session, study=study)]


def record_change(*, session: Session, actor: str, slug: str, before: str, body: dict) -> None:
    """A study's change as entries: one per status it moved to (open, pause, close), one "change" for the rest."""
    status = body.pop("status", None)
    if status is not None and status != before:
        record(session=session, actor=actor, action=STATUS_ACTIONS.get(status, "change"), study=slug, was=before)
    changed = {k: v for k, v in body.items() if k != "protocol"}
    if "protocol" in body:
        changed["protocol"] = "changed"
    if changed:
        record(session=session, actor=actor, action="change", study=slug, **changed)


async def exported(db, *, actor: str, study: str, files: list[str]) -> None:
    """Write the export's entry (its own transaction, committed before the data is read)."""
    await db.run(record, actor=actor, action="export", study=study, files=files)
