"""`coachlab backup`: a consistent copy of the study database, safe while serving."""

from __future__ import annotations

from pathlib import Path

from server.cli import DATABASE_URL_HELP, UsageError


def register(subparsers) -> None:
    p = subparsers.add_parser("backup", help="copy the study database while it is in use",
                              description="Write a consistent copy of a SQLite study database (SQLite's online backup "
                                          "API: answers still in the write-ahead log are included). For PostgreSQL it "
                                          "prints the pg_dump command to run instead.")
    p.add_argument("--database-url", help=DATABASE_URL_HELP)
    p.add_argument("--out", required=True, metavar="FILE", help="the copy to write (must not exist)")
    p.set_defaults(handler=run)


def run(args) -> int:
    from server.cli.serve import settings_from
    from server.core.backup import BackupError, backup

    settings = settings_from(args)
    try:
        done = backup(database_url=settings.database_url, out=Path(args.out))
    except BackupError as exc:
        raise UsageError(str(exc)) from None
    print(f"wrote {done.path} ({done.participants} participants, {done.responses} responses)")
    return 0
