"""Where a report's rows come from: an exported CSV file or the study database, read without writing.

Every failure becomes a `ReportError` whose message is the one line the command prints."""

from __future__ import annotations

from pathlib import Path


class ReportError(ValueError):
    """A report cannot be made from what it was given (a file, a value, an empty database): one line why."""


def csv_rows(path: str | Path) -> list[dict]:
    """The rows of an exported CSV file."""
    from analysis.load import DataError, read_csv

    try:
        return read_csv(path)
    except DataError as exc:
        raise ReportError(str(exc)) from None


def database_rows(database_url: str, reader):
    """reader(session) on an existing database, read-only (server.core.export.read_database)."""
    from server.core.export import UnreadableDatabase, read_database

    try:
        return read_database(database_url, reader)
    except UnreadableDatabase as exc:
        raise ReportError(str(exc)) from None


def study_rows(database_url: str, slug: str, kind: str, reader):
    """reader(session) for the study `slug`, which must exist and be of `kind` (a ReportError naming it otherwise)."""
    from server.core.errors import UNKNOWN_STUDY
    from server.studies.tables import Study

    def checked(session):
        study = session.get(Study, slug)
        if study is None:
            return UNKNOWN_STUDY, None
        if study.kind != kind:
            return f"study {slug} is a {study.kind} study, not a {kind} study", None
        return None, reader(session)

    refused, rows = database_rows(database_url, checked)
    if refused == UNKNOWN_STUDY:
        raise ReportError(f"{UNKNOWN_STUDY}: {slug}")
    if refused:
        raise ReportError(refused)
    return rows


def live_rows(*, csv: str | None, database_url: str | None) -> tuple[list[dict], list[dict]]:
    """live_sessions.csv and live_events.csv (beside `csv`), or the same rows from the database."""
    if csv is None:
        from server.live.export import event_rows_from, session_rows_from

        return database_rows(database_url, lambda s: (session_rows_from(s), event_rows_from(s)))
    base = Path(csv)
    names = ("live_sessions.csv", "live_events.csv")
    found = [base.with_name(n) for n in names] if base.name != names[0] else [base, base.with_name(names[1])]
    missing = [p.name for p in found if not p.exists()]
    if missing:
        raise ReportError(f"--models needs {' and '.join(missing)} beside {base.name} (`coachlab export` writes them)")
    return csv_rows(found[0]), csv_rows(found[1])
