"""`coachlab export`: write responses.csv, participants.csv, live_sessions.csv and live_events.csv from a study database."""

from __future__ import annotations

import sys
from pathlib import Path

from server.cli import UsageError


def register(subparsers) -> None:
    p = subparsers.add_parser("export", help="export the study data as CSV",
                              description="Write responses.csv (one row per answer), participants.csv, and the live "
                                          "sessions' live_sessions.csv and live_events.csv (docs/live.md).")
    p.add_argument("--database-url", help="SQLAlchemy URL (default $COACHLAB_DATABASE_URL or sqlite:///data/coachlab.db)")
    p.add_argument("--out", default="export", metavar="DIR", help="folder for the two files (default ./export; - prints responses.csv)")
    p.set_defaults(handler=run)


def run(args) -> int:
    from server import export
    from server.cli.serve import settings_from
    from server.live import export as live_export

    settings = settings_from(args)
    try:
        responses = export.response_rows(database_url=settings.database_url)
        participants = export.participant_rows(database_url=settings.database_url)
        live = export.read_database(settings.database_url, lambda s: (live_export.session_rows_from(s),
                                                                       live_export.event_rows_from(s)))
    except export.UnreadableDatabase as exc:
        raise UsageError(str(exc)) from None
    if args.out == "-":
        sys.stdout.write(export.to_csv(responses, export.RESPONSE_COLUMNS))
        return 0
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "responses.csv").write_text(export.to_csv(responses, export.RESPONSE_COLUMNS), encoding="utf-8")
    (out / "participants.csv").write_text(export.to_csv(participants, export.PARTICIPANT_COLUMNS), encoding="utf-8")
    (out / "live_sessions.csv").write_text(export.to_csv(live[0], live_export.SESSION_COLUMNS), encoding="utf-8")
    (out / "live_events.csv").write_text(export.to_csv(live[1], live_export.EVENT_COLUMNS), encoding="utf-8")
    print(f"wrote {out / 'responses.csv'} ({len(responses)} responses), {out / 'participants.csv'} ({len(participants)} "
          f"participants), {out / 'live_sessions.csv'} ({len(live[0])} live sessions) and {out / 'live_events.csv'} "
          f"({len(live[1])} events)")
    return 0
