"""What every export shares: spreadsheet-safe CSV, pseudonyms, times, and reading a database without writing.

Each study's feature folder builds its rows (server.dog.export, server.robot_study.export,
server.live.export); this module turns rows into CSV that neither breaks a row nor runs as a
formula, and reads a database for an export or a report without taking a write lock.
"""

from __future__ import annotations

import csv
import hashlib
import io
import re
from collections.abc import Iterable
from datetime import datetime

from fastapi.responses import PlainTextResponse
from sqlalchemy.exc import SQLAlchemyError

from server.core.db import make_engine, make_session_factory, read_only, sqlite_path

FORMULA_STARTS = ("=", "+", "-", "@")
BREAKING = re.compile(r"[\x00-\x1f\x7f-\x9f\u2028\u2029]")
"""Characters that end a row for some reader (csv, str.splitlines, a spreadsheet) or corrupt a cell."""


def iso_time(value: datetime | None) -> str:
    """A stored time as the exports write it (ISO 8601, milliseconds); empty for none."""
    return value.isoformat(timespec="milliseconds") if value is not None else ""


def worker_hash(worker_id: str | None, salt: str) -> str:
    """A stable pseudonym: the same worker gets the same hash within one database."""
    return hashlib.sha256(f"{salt}:{worker_id}".encode()).hexdigest()[:16] if worker_id else ""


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
        if _behind(database_url):
            raise UnreadableDatabase(f"the database {database_url} has an older schema than this version of "
                                     f"coachlab: start `coachlab serve --database-url {database_url}` once "
                                     f"to migrate it, then export") from None
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise UnreadableDatabase(f"cannot read the database {database_url}: {reason}") from None


def _behind(database_url: str) -> bool:
    from server.core.migrate import behind

    engine = make_engine(database_url)
    try:
        return behind(engine)
    except SQLAlchemyError:
        return False
    finally:
        engine.dispose()


def _escape(match: re.Match) -> str:
    code = ord(match.group())
    return f"\\x{code:02x}" if code < 256 else f"\\u{code:04x}"


def _safe(value):
    """A cell that can neither break its row nor run as a formula (numbers stay numbers).

    Control characters and line separators (refused in new ids, but possible in free-text
    answers and older data) are written as visible escapes, e.g. "\\x0d"; text a spreadsheet
    would run as a formula gets a leading apostrophe."""
    if not isinstance(value, str):
        return value
    value = BREAKING.sub(_escape, value)
    return "'" + value if value.startswith(FORMULA_STARTS) else value


def to_csv(rows: Iterable[dict], columns: list[str]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: _safe(row[k]) for k in columns})
    return buffer.getvalue()


class CSVResponse(PlainTextResponse):
    media_type = "text/csv"


def csv_response(body: str, filename: str) -> CSVResponse:
    """A CSV download named `filename`."""
    return CSVResponse(body, headers={"Content-Disposition": f'attachment; filename="{filename}"'})


async def csv_export(db, rows_from, columns, filename: str) -> CSVResponse:
    """`rows_from(session)` as a CSV download, read and written in one read-only transaction's thread."""
    return csv_response(await db.run(lambda session: to_csv(rows_from(session), columns), kind="read"), filename)
