"""Bring a database to the newest schema (Alembic), safely from several processes; and refuse
to make a fresh SQLite file where one existed (a deleted database must not come back empty).

Every head: the live sessions' tables are a branch of their own off the first revision.

`coachlab serve` leaves `<database>.created` beside a SQLite file it made. When the file
is gone but the marker is there, the study's data was lost or moved: serving would start
a new, empty study under the same address and returning participants would get 401s.
"""

from __future__ import annotations

from pathlib import Path

from alembic import command
from alembic.config import Config
from sqlalchemy import Engine, text

from server.core.db import sqlite_path, utcnow

MIGRATIONS = Path(__file__).parent.parent / "migrations"


class DatabaseMissing(RuntimeError):
    """The marker says a database existed where there is none; the message says what to do."""


def upgrade(engine: Engine) -> None:
    migrate(engine, "heads")


def migrate(engine: Engine, revision: str, step=command.upgrade) -> None:
    """Alembic's `step` (upgrade or downgrade) to `revision`, in one transaction.

    SQLite: with foreign keys off while it runs (checked before the commit), as Alembic's batch mode
    needs: a batch change rebuilds a table, and dropping the old copy of one that others reference
    ON DELETE CASCADE (participants) would delete their rows (a PRAGMA is ignored inside a transaction,
    so it is set on the connection before it begins)."""
    config = Config()
    config.set_main_option("script_location", str(MIGRATIONS))
    with engine.connect() as connection:
        sqlite = connection.dialect.name == "sqlite"
        raw = connection.connection.dbapi_connection
        if sqlite:
            raw.execute("PRAGMA foreign_keys=OFF")
        try:
            with connection.begin():
                if connection.dialect.name == "postgresql":
                    connection.execute(text("SELECT pg_advisory_xact_lock(20170805)"))
                config.attributes["connection"] = connection
                step(config, revision)
                if sqlite and (broken := connection.exec_driver_sql("PRAGMA foreign_key_check").first()):
                    raise RuntimeError(f"migrating to {revision} left a broken foreign key: {tuple(broken)}")
        finally:
            if sqlite:
                raw.execute("PRAGMA foreign_keys=ON")


def behind(engine: Engine) -> bool:
    """Whether the database has tables of an older schema than this code's (a read-only check)."""
    from alembic.runtime.migration import MigrationContext
    from alembic.script import ScriptDirectory

    config = Config()
    config.set_main_option("script_location", str(MIGRATIONS))
    with engine.connect() as connection:
        current = set(MigrationContext.configure(connection).get_current_heads())
    return bool(current) and current != set(ScriptDirectory.from_config(config).get_heads())


def marker(database_url: str) -> Path | None:
    path = sqlite_path(database_url)
    return path.with_name(path.name + ".created") if path is not None else None


def refuse_fresh(database_url: str, *, init: bool) -> None:
    """Raise DatabaseMissing if the SQLite file is missing (or empty) but its marker exists, unless `init`."""
    path, made = sqlite_path(database_url), marker(database_url)
    if init or made is None or not made.exists() or (path.exists() and path.stat().st_size > 0):
        return
    raise DatabaseMissing(f"no database at {path}, but {made.name} says one was made there "
                          f"({made.read_text().strip()}): restore it from a backup (see docs/operations.md), "
                          "or pass --init to start a new, empty study")


def mark_created(database_url: str, *, init: bool) -> None:
    """Leave the marker beside a SQLite database (a new one with `init`)."""
    made = marker(database_url)
    if made is not None and (init or not made.exists()):
        made.write_text(f"created {utcnow().isoformat(timespec='seconds')}\n")
