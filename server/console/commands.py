"""What the console's commands do on a database: collaborator tokens (`coachlab token`), each with its audit entries."""

from __future__ import annotations

from server.console import audit, tokens
from server.core.db import make_engine, make_session_factory
from server.core.migrate import upgrade


def token_action(*, session, action: str, actor: str, **kwargs):
    """create (studies=, label=), list or revoke (token_id=) in the caller's transaction; the result described."""
    if action == "list":
        return [tokens.describe(t) for t in tokens.listed(session=session)]
    if action == "create":
        row, token = tokens.create(session=session, studies=kwargs["studies"], label=kwargs.get("label"))
        audit.record_many(session=session, actor=actor, action="token-create", studies=row.studies, token=row.id,
                          label=row.label)
        return {**tokens.describe(row), "token": token}
    row, now = tokens.revoke(session=session, token_id=kwargs["token_id"])
    if now:
        audit.record_many(session=session, actor=actor, action="token-revoke", studies=row.studies, token=row.id,
                          label=row.label)
    return {**tokens.describe(row), "revoked_now": now}


def on_database(database_url: str, action: str, **kwargs):
    """One `coachlab token` action on a database (migrated first, as `coachlab serve` does), in one transaction."""
    engine = make_engine(database_url)
    try:
        upgrade(engine)
        with make_session_factory(engine)() as session, session.begin():
            return token_action(session=session, action=action, actor=audit.cli_actor(), **kwargs)
    finally:
        engine.dispose()


def record_export(database_url: str, studies: list[str], files: dict[str, list[str]]) -> None:
    """`coachlab export`'s audit entries, one per study exported (files: study -> its file names), in one
    transaction of its own; raises what the database raises (the command refuses to write the files then)."""
    engine = make_engine(database_url)
    try:
        with make_session_factory(engine)() as session, session.begin():
            for slug in studies:
                audit.record(session=session, actor=audit.cli_actor(), action="export", study=slug,
                             files=files.get(slug, []))
    finally:
        engine.dispose()
