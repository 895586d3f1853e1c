"""`coachlab replay SESSION_ID`: re-run a live session from its seed and stored log, checking every decision."""

from __future__ import annotations

import sys

from server.cli import DATABASE_URL_HELP, UsageError


def register(subparsers) -> None:
    p = subparsers.add_parser("replay", help="re-run a live session from the database and check every action",
                              description="Re-run a live session from its seed and its stored events; exit 0 when "
                                          "every decision matches the stored one, 1 at the first mismatch, 2 for an "
                                          "unknown session.")
    p.add_argument("session_id", metavar="SESSION_ID")
    p.add_argument("--database-url", help=DATABASE_URL_HELP)
    p.set_defaults(handler=run)


def load(database_url: str, session_id: str, reader):
    """reader(session, row) on the stored live session; UsageError for an unreadable database or an unknown id."""
    from server.core.export import UnreadableDatabase, read_database
    from server.live import store

    def read(session):
        row = store.find(session=session, session_id=session_id)
        return None if row is None else reader(session, row)

    try:
        out = read_database(database_url, read)
    except UnreadableDatabase as exc:
        raise UsageError(str(exc)) from None
    if out is None:
        raise UsageError(f"unknown live session {session_id}")
    return out


def run(args) -> int:
    from server.cli.serve import settings_from
    from server.live import store

    decisions, events, mismatch = load(settings_from(args).database_url, args.session_id,
                                       lambda session, row: store.replay_from_seed(session=session, row=row))
    if mismatch is not None:
        print(f"coachlab: replay of {args.session_id} differs at {mismatch}", file=sys.stderr)
        return 1
    print(f"replayed {args.session_id}: {decisions} decisions and {events} events from its seed; every action matches")
    return 0
