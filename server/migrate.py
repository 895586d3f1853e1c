"""Bring a database to the newest schema (Alembic), safely from several processes.

Every head: the live sessions' tables are a branch of their own off the first revision.
"""

from __future__ import annotations

from pathlib import Path

from alembic import command
from alembic.config import Config
from sqlalchemy import Engine, text

MIGRATIONS = Path(__file__).parent / "migrations"


def upgrade(engine: Engine) -> None:
    config = Config()
    config.set_main_option("script_location", str(MIGRATIONS))
    with engine.begin() as connection:
        if connection.dialect.name == "postgresql":
            connection.execute(text("SELECT pg_advisory_xact_lock(20170805)"))
        config.attributes["connection"] = connection
        command.upgrade(config, "heads")


def behind(engine: Engine) -> bool:
    """Whether the database has tables of an older schema than this code's (a read-only check)."""
    from alembic.runtime.migration import MigrationContext
    from alembic.script import ScriptDirectory

    config = Config()
    config.set_main_option("script_location", str(MIGRATIONS))
    with engine.connect() as connection:
        current = set(MigrationContext.configure(connection).get_current_heads())
    return bool(current) and current != set(ScriptDirectory.from_config(config).get_heads())
