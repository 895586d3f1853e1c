"""`coachlab token`: collaborator tokens for the researcher console: create (printed once), list, revoke."""

from __future__ import annotations

import json

from server.cli import DATABASE_URL_HELP, UsageError, database_url_after_action


def register(subparsers) -> None:
    p = subparsers.add_parser("token", help="collaborator tokens for the console: create, list, revoke",
                              description="A collaborator token sees only the studies it was made for, in the console "
                                          "(/console/) and the admin API; it is printed once and stored hashed.")
    p.add_argument("--database-url", help=DATABASE_URL_HELP)
    sub = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    after = [database_url_after_action()]
    c = sub.add_parser("create", help="a new token for these studies (printed once)", parents=after)
    c.add_argument("--study", required=True, metavar="SLUG[,SLUG]", help="the studies it may see")
    c.add_argument("--label", metavar="NAME", help="whose it is, for the list and the audit log")
    c.add_argument("--format", choices=("text", "json"), default="text")
    s = sub.add_parser("list", help="every token: id, studies, label, when made and revoked", parents=after)
    s.add_argument("--format", choices=("text", "json"), default="text")
    r = sub.add_parser("revoke", help="revoke a token (it is refused from then on)", parents=after)
    r.add_argument("id", metavar="ID")
    r.add_argument("--format", choices=("text", "json"), default="text")
    p.set_defaults(handler=run)


def _time(value) -> str:
    return value.isoformat(timespec="seconds") if value is not None else "-"


def run(args) -> int:
    from server.cli.serve import settings_from
    from server.console.commands import on_database
    from server.core.errors import NotFound, StudyError

    settings = settings_from(args)
    kwargs = {"create": lambda: {"studies": args.study.split(","), "label": args.label},
              "list": dict, "revoke": lambda: {"token_id": args.id}}[args.action]()
    try:
        result = on_database(settings.database_url, args.action, **kwargs)
    except StudyError as exc:  # an unknown study or token is named; a bad label says what is wrong with it
        named = getattr(args, {"create": "study", "revoke": "id"}.get(args.action, ""), None) \
            if isinstance(exc, NotFound) else None
        raise UsageError(exc.detail + (f": {named}" if named else "")) from None
    except Exception as exc:  # an unreachable server, an unwritable file: say which, in one line
        raise UsageError(f"cannot open database {settings.database_url}: {str(exc).splitlines()[0]}") from None
    if args.format == "json":
        print(json.dumps(result, indent=2, default=_time))
    elif args.action == "create":
        print(f"token {result['id']} for {', '.join(result['studies'])}" + (f" ({result['label']})" if result["label"] else ""))
        print(result["token"])
        print("It is shown this once: give it to your collaborator now (Authorization: Bearer TOKEN, or sign in at /console/).")
    elif args.action == "list":
        print(f"{'id':9} {'studies':24} {'created':20} {'revoked':20} label")
        for t in result:
            print(f"{t['id']:9} {','.join(t['studies']):24} {_time(t['created_at']):20} {_time(t['revoked_at']):20} {t['label']}")
    else:
        print(f"token {result['id']} revoked" + ("" if result["revoked_now"] else " already"))
    return 0
