"""A consistent copy of a study database, taken while the server runs.

A plain `cp` of a SQLite file misses answers still in its write-ahead log. SQLite's
online backup API copies one snapshot of the database, WAL included, while writers carry
on; the copy is checked and only then moved into place. PostgreSQL is pg_dump's job.
"""

from __future__ import annotations

import os
import shlex
import sqlite3
from dataclasses import dataclass
from pathlib import Path

from sqlalchemy.engine import make_url

from server.core.db import LOCK_TIMEOUT_S, sqlite_path


class BackupError(RuntimeError):
    """Why no backup was written, in one line."""


@dataclass(frozen=True)
class Backup:
    path: Path
    participants: int
    responses: int


def pg_dump_command(database_url: str, out: Path) -> str:
    url = make_url(database_url).set(drivername="postgresql")
    return f"pg_dump --format=custom --file={shlex.quote(str(out))} {shlex.quote(url.render_as_string(hide_password=False))}"


def backup(*, database_url: str, out: Path) -> Backup:
    """Copy the SQLite database at `database_url` to `out` (which must not exist yet)."""
    path = sqlite_path(database_url)
    if path is None:
        if make_url(database_url).get_backend_name() == "postgresql":
            raise BackupError(f"back up PostgreSQL with pg_dump: {pg_dump_command(database_url, out)}")
        raise BackupError(f"cannot back up {database_url}: only SQLite files and PostgreSQL are supported")
    if not path.exists():
        raise BackupError(f"no database at {path}")
    if out.exists():
        raise BackupError(f"{out} already exists: choose a new file name")
    if not out.parent.is_dir():
        raise BackupError(f"cannot write {out}: {out.parent} is not a folder")
    partial = out.with_name(out.name + ".partial")
    source = sqlite3.connect(f"file:{path}?mode=rw", uri=True, timeout=LOCK_TIMEOUT_S)
    try:
        copy = sqlite3.connect(partial)
        try:
            source.backup(copy)  # all pages in one step: one snapshot
            if (verdict := copy.execute("PRAGMA quick_check").fetchone()[0]) != "ok":
                raise BackupError(f"the copy of {path} failed its check: {verdict}")
            counts = [copy.execute(f"SELECT count(*) FROM {t}").fetchone()[0] for t in ("participants", "responses")]
        finally:
            copy.close()
        with partial.open("rb") as f:
            os.fsync(f.fileno())
        os.replace(partial, out)
    except sqlite3.Error as exc:
        raise BackupError(f"cannot back up {path}: {exc}") from None
    finally:
        source.close()
        partial.unlink(missing_ok=True)
    return Backup(out, *counts)
