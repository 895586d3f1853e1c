"""`coachlab serve`: run the study server (migrating the database first)."""

from __future__ import annotations

import errno
import os
import socket
from urllib.parse import quote

from server.cli import DATABASE_URL_HELP, UsageError, check_range


def register(subparsers) -> None:
    p = subparsers.add_parser("serve", help="run the study web server",
                              description="Serve the dog study, the robot study and their API. Settings also come "
                                          "from COACHLAB_* variables.")
    p.add_argument("--host", default="127.0.0.1", help="interface to listen on (default 127.0.0.1; 0.0.0.0 in Docker)")
    p.add_argument("--port", type=int, default=8000, help="port (default 8000)")
    p.add_argument("--database-url", help=DATABASE_URL_HELP)
    p.add_argument("--protocol", metavar="FILE", help="a JSON protocol instead of the paper's dog study")
    p.add_argument("--robot-protocol", metavar="FILE",
                   help="a JSON robot-study protocol (docs/robot-study.md) instead of the defaults")
    p.add_argument("--workers", type=int, default=1, help="worker processes (use PostgreSQL for more than a few)")
    p.add_argument("--init", action="store_true",
                   help="make a new, empty SQLite database even where a marker says one existed (it was deleted or moved)")
    p.add_argument("--cohort", choices=("live", "pilot"),
                   help="pilot: mark every participant of this server as a pilot (default $COACHLAB_COHORT or live)")
    p.set_defaults(handler=run)


def settings_from(args):
    """Settings from COACHLAB_* variables, overridden by the flags given."""
    from pydantic import ValidationError

    from server.core.config import Settings

    overrides = {"database_url": args.database_url, "protocol_file": getattr(args, "protocol", None),
                 "robot_protocol_file": getattr(args, "robot_protocol", None),
                 "cohort": getattr(args, "cohort", None)}
    try:
        return Settings(**{k: v for k, v in overrides.items() if v is not None})
    except ValidationError as exc:  # a bad COACHLAB_* variable: name it, in one line
        first = exc.errors()[0]
        raise UsageError(f"COACHLAB_{str(first['loc'][0]).upper()}: {first['msg']}") from None


def check_port_free(host: str, port: int) -> None:
    """Refuse a port another server holds before anything is printed, written or migrated."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as uvicorn binds: TIME_WAIT is no obstacle
        try:
            probe.bind((host, port))
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                raise UsageError(f"port {port} on {host} is in use (another coachlab serve?): choose another with --port") from None
            raise UsageError(f"cannot listen on {host}:{port}: {exc.strerror}") from None


def run(args) -> int:
    from server.core.admin_token import WeakAdminToken, resolve_admin_token
    from server.core.app import create_app
    from server.core.db import make_engine, make_session_factory
    from server.core.migrate import DatabaseMissing, mark_created, refuse_fresh, upgrade
    from server.core.serving import serve
    from server.dog.export import facts_conflict
    from study.dog.protocol import ProtocolError, load_protocol
    from study.dog.texts import DEFAULT_CONSENT
    from study.robot_study.protocol import RobotProtocol

    check_range(args.workers, "--workers", 1)
    check_range(args.port, "--port", 1, 65535)
    settings = settings_from(args)
    try:
        protocol = load_protocol(settings.protocol_file)
        load_protocol(settings.robot_protocol_file, RobotProtocol)
    except ProtocolError as exc:
        raise UsageError(str(exc)) from None
    check_port_free(args.host, args.port)
    engine = None
    conflict = None
    try:
        refuse_fresh(settings.database_url, init=args.init)
        engine = make_engine(settings.database_url)
        upgrade(engine)
        with make_session_factory(engine)() as session:
            conflict = facts_conflict(session, protocol.facts())
    except DatabaseMissing as exc:
        raise UsageError(str(exc)) from None
    except Exception as exc:  # a bad URL, an unreachable server or an unwritable file: say which, in one line
        raise UsageError(f"cannot open database {settings.database_url}: {str(exc).splitlines()[0]}") from None
    finally:
        if engine is not None:
            engine.dispose()
    if conflict is not None:
        raise UsageError(conflict)
    mark_created(settings.database_url, init=args.init)
    try:
        token, path = resolve_admin_token(settings)
    except WeakAdminToken as exc:
        raise UsageError(str(exc)) from None
    except OSError as exc:
        raise UsageError(f"cannot keep the admin token in {exc.filename}: {exc.strerror} (set COACHLAB_ADMIN_TOKEN or COACHLAB_DATA_DIR)") from None
    host = "127.0.0.1" if args.host in ("0.0.0.0", "::") else args.host
    print(f"CoachLab study:    http://{host}:{args.port}/study/", flush=True)
    print(f"Robot study:       http://{host}:{args.port}/robot-study/", flush=True)
    print(f"Database:          {settings.database_url}", flush=True)
    if protocol.texts.consent == DEFAULT_CONSENT:
        print("Consent:           the default's placeholders (set texts.consent in a protocol file before a real launch)", flush=True)
    if settings.cohort != "live":
        print(f"Cohort:            every participant is marked {settings.cohort}", flush=True)
    print(f"Admin token:       {token}" + (f"  (stored in {path})" if path else "  (from COACHLAB_ADMIN_TOKEN)"), flush=True)
    print(f"Console:           http://{host}:{args.port}/console/#token={quote(token, safe='')}", flush=True)
    print(f"Progress:          curl -H 'Authorization: Bearer {token}' http://{host}:{args.port}/api/admin/summary", flush=True)
    if args.workers == 1:
        serve(create_app(settings), host=args.host, port=args.port, header_timeout=settings.header_timeout_s,
              log_level="info")
    else:
        os.environ["COACHLAB_DATABASE_URL"] = settings.database_url
        os.environ["COACHLAB_ADMIN_TOKEN"] = token
        os.environ["COACHLAB_COHORT"] = settings.cohort
        if settings.protocol_file:
            os.environ["COACHLAB_PROTOCOL_FILE"] = str(settings.protocol_file)
        if settings.robot_protocol_file:
            os.environ["COACHLAB_ROBOT_PROTOCOL_FILE"] = str(settings.robot_protocol_file)
        os.environ["COACHLAB_HEADER_TIMEOUT_S"] = str(settings.header_timeout_s)
        serve("server.core.app:app_from_env", host=args.host, port=args.port, header_timeout=settings.header_timeout_s,
              workers=args.workers, log_level="info")
    return 0
