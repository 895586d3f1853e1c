"""`coachlab study`: create, list, show, open, pause, close and copy the server's studies (docs/studies.md)."""

from __future__ import annotations

import json
from pathlib import Path

from server.cli import DATABASE_URL_HELP, UsageError, database_url_after_action

TRANSITIONS = {"open": "open", "pause": "paused", "close": "closed"}
"""Command -> the status it sets."""


def register(subparsers) -> None:
    p = subparsers.add_parser("study", help="the server's studies: create, list, show, open, pause, close, copy",
                              description="A study is a slug, a kind (dog or robot), a protocol and a status: "
                                          "draft, open, paused or closed. Its participants' page is /s/SLUG/.")
    p.add_argument("--database-url", help=DATABASE_URL_HELP)
    sub = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    after = [database_url_after_action()]
    c = sub.add_parser("create", help="a new study (a draft)", parents=after)
    c.add_argument("slug", metavar="SLUG", help="lowercase letters, digits and hyphens (its URL: /s/SLUG/)")
    c.add_argument("--kind", choices=("dog", "robot"), required=True, help="the dog study's or the robot study's kind")
    c.add_argument("--protocol", metavar="FILE", help="a JSON protocol of the kind (default: the kind's default)")
    c.add_argument("--title", help="its title (default: the slug)")
    c.add_argument("--exclude", metavar="SLUG,...", help="studies whose participants may not take part in this one")
    c.add_argument("--format", choices=("text", "json"), default="text")
    for name in ("list", "show"):
        s = sub.add_parser(name, help="every study with its counts" if name == "list" else "one study in full",
                           parents=after)
        if name == "show":
            s.add_argument("slug", metavar="SLUG")
        s.add_argument("--format", choices=("text", "json"), default="text", help="text (default) or JSON")
    for name, status in TRANSITIONS.items():
        t = sub.add_parser(name, help=f"make the study {status}", parents=after)
        t.add_argument("slug", metavar="SLUG")
        t.add_argument("--format", choices=("text", "json"), default="text")
    k = sub.add_parser("copy", help="a new draft with the study's kind, protocol and exclusions", parents=after)
    k.add_argument("slug", metavar="SLUG")
    k.add_argument("new", metavar="NEW")
    k.add_argument("--title", help="its title (default: the study's, with (copy))")
    k.add_argument("--format", choices=("text", "json"), default="text")
    p.set_defaults(handler=run)


def _protocol(path: str | None) -> dict | None:
    if path is None:
        return None
    try:
        return json.loads(Path(path).read_text())
    except OSError as exc:
        raise UsageError(f"cannot read protocol {path}: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise UsageError(f"protocol {path} is not JSON: {exc.msg} at line {exc.lineno}") from None


def _arguments(args) -> tuple[str, dict]:
    if args.action == "create":
        exclude = [s for s in (args.exclude or "").split(",") if s]
        return "create", {"slug": args.slug, "kind": args.kind, "title": args.title,
                          "protocol": _protocol(args.protocol), "exclude_studies": exclude}
    if args.action in TRANSITIONS:
        return "change", {"slug": args.slug, "status": TRANSITIONS[args.action]}
    if args.action == "copy":
        return "copy", {"slug": args.slug, "new_slug": args.new, "title": args.title}
    return args.action, ({"slug": args.slug} if args.action == "show" else {})


def _time(value) -> str:
    return value.isoformat(timespec="seconds") if value is not None else "-"


def _total(counts: dict, key: str) -> int:
    return sum(c[key] for conditions in counts.values() for c in conditions.values())


def _text(study: dict) -> str:
    lines = [f"{k + ':':17}{v}" for k, v in (
        ("study", study["slug"]), ("kind", study["kind"]), ("title", study["title"]), ("status", study["status"]),
        ("link", f"/s/{study['slug']}/"), ("excludes", ", ".join(study["exclude_studies"]) or "-"),
        ("created", _time(study["created_at"])), ("opened", _time(study["opened_at"])),
        ("closed", _time(study["closed_at"])))]
    for cohort, conditions in sorted(study["counts"].items()):
        for condition, c in sorted(conditions.items()):
            lines.append(f"{cohort + ' ' + condition + ':':17}{c['started']} started, {c['completed']} completed, "
                         f"{c['active']} active, {c['abandoned']} abandoned")
    return "\n".join(lines)


def run(args) -> int:
    from server.cli.serve import settings_from
    from server.core.errors import StudyError
    from server.studies.service import on_database

    settings = settings_from(args)
    action, kwargs = _arguments(args)
    try:
        result = on_database(settings.database_url, action, active_minutes=settings.active_minutes, **kwargs)
    except StudyError as exc:
        raise UsageError(exc.detail) from None
    except Exception as exc:  # an unreachable server, an unwritable file: say which, in one line
        raise UsageError(f"cannot open database {settings.database_url}: {str(exc).splitlines()[0]}") from None
    if args.format == "json":
        print(json.dumps(result, indent=2, default=_time))
    elif action == "list":
        print(f"{'slug':20} {'kind':6} {'status':7} {'started':>8} {'completed':>9}  title")
        for s in result:
            print(f"{s['slug']:20} {s['kind']:6} {s['status']:7} {_total(s['counts'], 'started'):>8} "
                  f"{_total(s['counts'], 'completed'):>9}  {s['title']}")
    else:
        print(_text(result))
    return 0
