"""Engine, declarative base and sessions.

SQLite gets WAL, foreign keys, a busy timeout and `BEGIN IMMEDIATE` transactions: every
request that reads then writes (registration, answering a trial) takes the write lock
up front, so two workers never interleave and nothing fails on a lock upgrade.
Read-only work (exports, health) uses `read_only(engine)`, a plain deferred BEGIN.
PostgreSQL uses its own locks (see `lock_assignment`).

Every wait is short (`LOCK_TIMEOUT_S`): a lock or a connection that does not come in
time is an error the server answers with 503, never a request that hangs.
"""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path

from sqlalchemy import DateTime, Engine, create_engine, event, text
from sqlalchemy.engine import make_url
from sqlalchemy.orm import DeclarativeBase, Session, sessionmaker
from sqlalchemy.types import TypeDecorator


class UTCDateTime(TypeDecorator):
    """Aware UTC datetimes on every backend (SQLite would hand back naive ones)."""

    impl = DateTime(timezone=True)
    cache_ok = True

    def process_bind_param(self, value: datetime | None, dialect):
        if value is None:
            return None
        if value.tzinfo is None:
            raise ValueError("naive datetime: pass an aware UTC time")
        value = value.astimezone(UTC)
        return value.replace(tzinfo=None) if dialect.name == "sqlite" else value

    def process_result_value(self, value: datetime | None, dialect):
        if value is None:
            return None
        return value.replace(tzinfo=UTC) if value.tzinfo is None else value.astimezone(UTC)


def utcnow() -> datetime:
    return datetime.now(UTC)


class Base(DeclarativeBase):
    type_annotation_map = {datetime: UTCDateTime}


def sqlite_path(database_url: str) -> Path | None:
    url = make_url(database_url)
    if url.get_backend_name() != "sqlite" or url.database in (None, "", ":memory:"):
        return None
    return Path(url.database)


LOCK_TIMEOUT_S = 5
"""Longest wait for a lock (SQLite's busy timeout, PostgreSQL's lock_timeout) or a pooled connection."""
STATEMENT_TIMEOUT_S = 15
"""PostgreSQL: the longest any statement may run."""


def make_engine(database_url: str, *, pool_size: int = 5) -> Engine:
    """An engine whose pool holds exactly `pool_size` connections (no overflow)."""
    url = make_url(database_url)
    if url.get_backend_name() == "postgresql" and url.drivername == "postgresql":
        url = url.set(drivername="postgresql+psycopg")
    pool = {"pool_size": pool_size, "max_overflow": 0, "pool_timeout": LOCK_TIMEOUT_S}
    if url.get_backend_name() != "sqlite":
        connect_args = {}
        if url.get_backend_name() == "postgresql":
            connect_args = {"connect_timeout": LOCK_TIMEOUT_S,
                            "options": f"-c lock_timeout={LOCK_TIMEOUT_S * 1000} "
                                       f"-c statement_timeout={STATEMENT_TIMEOUT_S * 1000} "
                                       f"-c idle_in_transaction_session_timeout={STATEMENT_TIMEOUT_S * 2000}"}
        return create_engine(url, pool_pre_ping=True, connect_args=connect_args, **pool)
    path = sqlite_path(database_url)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
    else:
        pool = {}  # in-memory databases use a single-connection pool
    engine = create_engine(url, connect_args={"timeout": LOCK_TIMEOUT_S, "check_same_thread": False}, **pool)

    @event.listens_for(engine, "connect")
    def _on_connect(dbapi_connection, _record):
        dbapi_connection.isolation_level = None  # we emit BEGIN ourselves
        cursor = dbapi_connection.cursor()
        cursor.execute("PRAGMA journal_mode=WAL")
        cursor.execute("PRAGMA foreign_keys=ON")
        cursor.execute("PRAGMA synchronous=FULL")
        cursor.execute(f"PRAGMA busy_timeout={LOCK_TIMEOUT_S * 1000}")
        cursor.close()

    @event.listens_for(engine, "begin")
    def _on_begin(connection):
        connection.exec_driver_sql("BEGIN" if connection.get_execution_options().get("coachlab_read_only") else "BEGIN IMMEDIATE")

    return engine


def make_session_factory(engine: Engine) -> sessionmaker[Session]:
    return sessionmaker(bind=engine, expire_on_commit=False)


def transaction_memo(session: Session, name: str) -> dict:
    """A dict that lives as long as the session's present transaction (a rolled-back one's is forgotten):
    what a batched transaction (server.core.transactions) would otherwise look up once per job."""
    transaction = session.get_transaction()
    held = session.info.get(name)
    if held is None or held[0] is not transaction:
        held = session.info[name] = (transaction, {})
    return held[1]


def read_only(engine: Engine) -> Engine:
    """The same pool, but transactions that take no write lock (SQLite's deferred BEGIN)."""
    return engine.execution_options(coachlab_read_only=True)


def ping(session: Session) -> str:
    """Round-trip to the database; the backend's name."""
    session.execute(text("SELECT 1"))
    return session.get_bind().dialect.name


def lock_assignment(session: Session) -> None:
    """Serialise condition assignment: one registration at a time decides.

    SQLite already holds the write lock (BEGIN IMMEDIATE); PostgreSQL takes a
    transaction-scoped advisory lock, released at commit or rollback.
    """
    transaction = session.get_transaction()
    if session.get_bind().dialect.name == "postgresql" and session.info.get("assignment_locked") is not transaction:
        session.execute(text("SELECT pg_advisory_xact_lock(20170806)"))
        session.info["assignment_locked"] = transaction  # held to the end of this transaction: once is enough
