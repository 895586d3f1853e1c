"""`coachlab export`: write the study's CSV files (the live sessions' too) and study.json from its database."""

from __future__ import annotations

import sys
from pathlib import Path

from server.cli import DATABASE_URL_HELP, UsageError


def register(subparsers) -> None:
    p = subparsers.add_parser("export", help="export the study data as CSV",
                              description="Write responses.csv (one row per answer), participants.csv, questionnaire.csv, "
                                          "comprehension.csv, the live sessions' live_sessions.csv and live_events.csv "
                                          "(docs/live.md), the robot study's robot_participants.csv, robot_curves.csv "
                                          "and robot_questionnaire.csv (docs/robot-study.md) and study.json (the study's facts, read by `coachlab report`).")
    p.add_argument("--database-url", help=DATABASE_URL_HELP)
    p.add_argument("--study", metavar="SLUG",
                   help="one study's files only (its kind's, each row with its slug, and its study.json); default: the "
                        "default studies' files and the live sessions' in DIR, every other study's in DIR/SLUG/")
    p.add_argument("--out", default="export", metavar="DIR", help="folder for the files (default ./export; - prints responses.csv)")
    p.set_defaults(handler=run)


def run(args) -> int:
    from server.cli.serve import settings_from
    from server.core.export import UnreadableDatabase, read_database
    from server.dog import export
    from server.live import export as live_export
    from server.robot_study import export as robot_export
    from server.studies.export import other_studies, study_files

    settings = settings_from(args)
    try:
        if args.study is not None:
            return _one_study(args, settings.database_url)
        files = export.export_files(database_url=settings.database_url,
                                    exports={**export.EXPORTS, **live_export.EXPORTS, **robot_export.EXPORTS})
        others = read_database(settings.database_url, lambda session: {
            slug: study_files(session, slug) for slug in other_studies(session)})
    except UnreadableDatabase as exc:
        raise UsageError(str(exc)) from None
    dog, robot = sorted(set(export.EXPORTS) | {"study.json"}), sorted(robot_export.EXPORTS)
    _audit(settings.database_url, {"dog": [f for f in files if f in dog], "robot": [f for f in files if f in robot],
                                   **{slug: sorted(theirs) for slug, theirs in others.items()}})
    if args.out == "-":
        sys.stdout.write(files["responses.csv"][0])
        return 0
    out = Path(args.out)
    _write(out, files)
    for slug, theirs in others.items():
        _write(out / slug, theirs)
    counts = {name: n for name, (_, n) in files.items()}
    print(f"wrote {out / 'responses.csv'} ({counts['responses.csv']} responses), participants.csv "
          f"({counts['participants.csv']} participants), questionnaire.csv ({counts['questionnaire.csv']} answers), "
          f"comprehension.csv ({counts['comprehension.csv']} answers), live_sessions.csv "
          f"({counts['live_sessions.csv']} live sessions), live_events.csv ({counts['live_events.csv']} events), "
          f"robot_participants.csv ({counts['robot_participants.csv']} robot-study participants), robot_curves.csv, "
          f"robot_questionnaire.csv"
          + (" and study.json" if "study.json" in files else " (no study.json: no server has served this database yet)")
          + "".join(f"; {out / slug}/ ({_rows(theirs)})" for slug, theirs in others.items()))
    return 0


def _audit(database_url: str, files: dict[str, list[str]]) -> None:
    """The audit log's entries for this export (server.console.audit), before any file is written."""
    from sqlalchemy.exc import SQLAlchemyError

    from server.console.commands import record_export

    try:
        record_export(database_url, list(files), files)
    except SQLAlchemyError as exc:
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise UsageError(f"cannot write the export's audit entry to {database_url}: {reason}") from None


def _write(out: Path, files: dict[str, tuple[str, int]]) -> None:
    try:
        out.mkdir(parents=True, exist_ok=True)
        for name, (text, _) in files.items():
            (out / name).write_text(text, encoding="utf-8")
    except OSError as exc:
        raise UsageError(f"cannot write to {out}: {exc.strerror}") from None


def _rows(files: dict[str, tuple[str, int]]) -> str:
    return ", ".join(f"{name} {n}" for name, (_, n) in files.items() if name.endswith(".csv"))


def _one_study(args, database_url: str) -> int:
    """`--study SLUG`: that study's files in --out (or its responses / participants CSV on stdout)."""
    from server.core.errors import StudyError
    from server.core.export import read_database
    from server.studies.export import study_files

    try:
        files = read_database(database_url, lambda session: study_files(session, args.study))
    except StudyError as exc:
        raise UsageError(f"{exc.detail}: {args.study}") from None
    _audit(database_url, {args.study: sorted(files)})
    if args.out == "-":
        sys.stdout.write(files.get("responses.csv", files.get("robot_participants.csv"))[0])
        return 0
    out = Path(args.out)
    _write(out, files)
    print(f"wrote {out}/: {_rows(files)}" + (" and study.json" if "study.json" in files else ""))
    return 0
