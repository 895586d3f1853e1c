"""Live sessions in the database: create, find, recover (checkpoint + replay), write batches, leases.

Plain functions with keyword-only arguments; the runner calls them from worker threads.
A Batch is what one driver hands the writer at once: the events applied since the last
batch (each with its sequence number), the actions decided since then, the session's
counters, the lease renewal (or its release) and, now and then, a checkpoint. A batch
commits only while its driver still holds the lease, so two workers never both write
one session.
"""

from __future__ import annotations

import hashlib
import os
import secrets
import socket
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from datetime import datetime, timedelta
from functools import cache

from sqlalchemy import Update, bindparam, insert, select, update
from sqlalchemy.orm import Session
from sqlalchemy.orm.util import identity_key

from server.core.db import utcnow
from server.live.tables import (
    LiveActionsRow,
    LiveCheckpointRow,
    LiveEventRow,
    LiveSessionRow,
)
from study.checks import settings_from
from study.live import Event, LiveSession, Mismatch, Outcome, replay
from study.live.replay import LoggedEvent
from study.robot.learners import agent_config
from study.robot.readings import configs_of
from study.robot.turtlebot import RobotConfig

__all__ = ["Batch", "LeaseLost", "OutOfStep", "new_session", "find", "find_by_token", "token_matches", "build", "recover", "stored_log",
           "write", "take_lease", "worker_name", "status", "replay_from_seed"]

HOST = socket.gethostname()


class LeaseLost(Exception):
    """Another worker holds the session now: this driver must stop."""


class OutOfStep(Exception):
    """The stored log does not end where this batch begins (an earlier batch failed): nothing more is stored."""


@dataclass
class Batch:
    session_id: str
    owner: str
    events: list[tuple[int, Outcome]] = field(default_factory=list)
    """(seq, outcome), seq following on from the stored log's last."""
    first_step: int = 1
    """The decision `actions` starts at: one past the stored log's last."""
    after_seq: int = 0
    """The stored log's last event before this batch."""
    actions: str = ""
    state: dict = field(default_factory=dict)
    lease_seconds: float | None = None
    """Renew the lease for this long; None releases it."""
    checkpoint: tuple[int, int, bytes] | None = None
    """(step, last event seq, snapshot)."""
    at: datetime = field(default_factory=utcnow)


def worker_name() -> str:
    """This process as a lease holder: host, pid and a nonce (a restarted pid is another holder)."""
    return f"{HOST}:{os.getpid()}:{secrets.token_hex(4)}"


def _holder_alive(owner: str) -> bool:
    host, _, rest = owner.partition(":")
    pid = rest.partition(":")[0]
    if host != HOST or not pid.isdigit():
        return True  # another machine: trust its lease until it runs out
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _hash(token: str) -> str:
    return hashlib.sha256(token.encode()).hexdigest()


def new_session(*, session: Session, algorithm: str, seed: int | None, label: str | None,
                agent_overrides: dict | None = None, limit_step: int | None = None,
                token: str | None = None, setup: Sequence[Event] = (), reading: str = "paper") -> tuple[LiveSessionRow, str]:
    """A new session row and its token (`token`, or a fresh one); `reading` (study.robot.readings) sets the
    learner's and the robot's settings, `agent_overrides` change the learner's on top, `limit_step`
    ends the session after that decision, `setup` are its first events (stored at step 0, applied
    when it first runs: e.g. no cylinder)."""
    token = token or secrets.token_urlsafe(32)
    now = utcnow()
    config, robot = configs_of(reading, algorithm, agent_overrides)
    row = LiveSessionRow(id=secrets.token_hex(8), token_hash=_hash(token), algorithm=algorithm,
                         seed=secrets.randbelow(2**31) if seed is None else seed, label=label,
                         agent_config=asdict(config), reading=reading, robot_config=asdict(robot),
                         limit_step=limit_step, created_at=now, updated_at=now,
                         step=0, t=0.0, paused=False, mode="train", n_plus1=0, n_plus4=0, n_minus1=0,
                         n_events=len(setup))
    session.add(row)
    session.flush()
    if setup:
        session.execute(_INSERT_EVENTS, [_event_values(row.id, seq, Outcome(event, 0), now)
                                         for seq, event in enumerate(setup, 1)])
    return row, token


def find(*, session: Session, session_id: str) -> LiveSessionRow | None:
    return session.get(LiveSessionRow, session_id) if len(session_id) <= 32 else None


def find_by_token(*, session: Session, token: str) -> LiveSessionRow | None:
    """The session this token drives, whichever it is."""
    return session.scalar(select(LiveSessionRow).where(LiveSessionRow.token_hash == _hash(token)))


def token_matches(row: LiveSessionRow, token: str | None) -> bool:
    return token is not None and secrets.compare_digest(row.token_hash, _hash(token))


def status(row: LiveSessionRow) -> dict:
    """The API's view of a stored session."""
    return {"session_id": row.id, "algorithm": row.algorithm, "step": row.step, "t": round(row.t, 3),
            "paused": row.paused, "mode": row.mode,
            "feedback": {"+1": row.n_plus1, "+4": row.n_plus4, "-1": row.n_minus1}}


def build(row: LiveSessionRow) -> LiveSession:
    """The session as it was created: its seed and its stored learner and robot settings."""
    config = settings_from(type(agent_config(row.algorithm)), row.agent_config)
    robot = settings_from(RobotConfig, row.robot_config or {})
    return LiveSession(row.algorithm, row.seed, config, limit_step=row.limit_step, robot_config=robot)


def stored_log(*, session: Session, row: LiveSessionRow, after_seq: int = 0, from_step: int = 1
               ) -> tuple[list[LoggedEvent], list[int]]:
    """Events after `after_seq` in order, and the actions of decisions from_step..row.step."""
    events = [LoggedEvent(e.step, _event(e), e.credited_step) for e in session.scalars(
        select(LiveEventRow).where(LiveEventRow.session_id == row.id, LiveEventRow.seq > after_seq)
        .order_by(LiveEventRow.seq))]
    log, end = [], 1
    for chunk in session.scalars(select(LiveActionsRow).where(LiveActionsRow.session_id == row.id)
                                 .order_by(LiveActionsRow.first_step)):
        if chunk.first_step != end:
            raise ValueError(f"the action log of {row.id} has a gap at step {end}")
        log.append(chunk.actions)
        end += len(chunk.actions)
    actions = "".join(log)[from_step - 1:row.step]
    return events, [int(a) for a in actions]


def _event(e: LiveEventRow) -> Event:
    if e.kind.startswith("place_"):
        return Event(e.kind, x=e.x, y=e.y)
    return Event(e.kind, value=e.value, mode=e.mode)


def recover(*, session: Session, row: LiveSessionRow) -> tuple[LiveSession, int, Mismatch | None]:
    """The session at its stored step: the latest checkpoint (if it loads) plus the events and
    decisions stored after it. Returns (session, last event seq applied, first mismatch or None)."""
    live, after = None, 0
    checkpoint = session.get(LiveCheckpointRow, row.id)
    if checkpoint is not None:
        try:
            live, after = LiveSession.restore(checkpoint.data), checkpoint.seq
        except Exception:  # written by other code: fall back on the seed and the whole log
            live, after = None, 0
    if live is None:
        live = build(row)
    events, actions = stored_log(session=session, row=row, after_seq=after, from_step=live.step + 1)
    mismatch = replay(live, events, actions, upto=row.step)
    return live, row.n_events, mismatch


def replay_from_seed(*, session: Session, row: LiveSessionRow) -> tuple[int, int, Mismatch | None]:
    """Re-run the whole stored session from its seed, checkpoints ignored: (decisions, events, first mismatch)."""
    events, actions = stored_log(session=session, row=row)
    return len(actions), len(events), replay(build(row), events, actions, upto=row.step)


SESSIONS, EVENTS, ACTIONS_TABLE = LiveSessionRow.__table__, LiveEventRow.__table__, LiveActionsRow.__table__
_INSERT_EVENTS, _INSERT_ACTIONS = insert(EVENTS), insert(ACTIONS_TABLE)


def _event_values(session_id: str, seq: int, o: Outcome, at: datetime) -> dict:
    """One event's row, every column named (one executemany takes a batch's events whatever their kinds)."""
    e, c = o.event, o.credit
    row = dict(session_id=session_id, seq=seq, step=o.step, kind=e.kind, mode=e.mode, received_at=at, value=None,
               credited_step=None, trace=None, probs=None, shares=None, x=None, y=None, heading=None)
    if e.kind == "feedback":
        row["value"] = float(e.value)
        row["credited_step"] = o.credited_step
        if c is not None:
            row["trace"], row["probs"] = c.trace, None if c.probs is None else [round(float(p), 6) for p in c.probs]
            row["shares"] = [[o.step - back, round(share, 6)] for back, share in c.shares] or None
    elif e.kind.startswith("place_"):
        row["x"], row["y"] = float(e.x), float(e.y)
    elif e.kind == "reset_robot":
        row["x"], row["y"], row["heading"] = o.pose
    return row


def write(*, session: Session, batch: Batch) -> None:
    """Store one batch, if its driver still holds the lease (LeaseLost otherwise) and the stored log
    ends where the batch begins (OutOfStep otherwise), so the log never has a gap or a fork.

    Core statements built once (`_advance`, `_INSERT_EVENTS`, `_INSERT_ACTIONS`), not ORM objects or
    statements built per batch: every driver stores a batch at least once a second, on a thread
    sharing the interpreter with the ticking sessions, and building the statements cost more than
    running them. A session row the caller's Session has loaded is expired, so it reads the new state."""
    values = dict(batch.state, updated_at=batch.at,
                  lease_owner=batch.owner if batch.lease_seconds is not None else None,
                  lease_until=batch.at + timedelta(seconds=batch.lease_seconds) if batch.lease_seconds is not None else None)
    session.flush()  # the caller's pending changes (a lease just taken) before the statements below see the row
    connection = session.connection()
    done = connection.execute(_advance(tuple(values)), {"w_id": batch.session_id, "w_owner": batch.owner,
                                                        "w_step": batch.first_step - 1, "w_seq": batch.after_seq,
                                                        **{f"v_{k}": v for k, v in values.items()}})
    if done.rowcount != 1:
        owner = session.scalar(select(SESSIONS.c.lease_owner).where(SESSIONS.c.id == batch.session_id))
        raise LeaseLost(batch.session_id) if owner != batch.owner else OutOfStep(batch.session_id)
    if (loaded := session.identity_map.get(identity_key(LiveSessionRow, batch.session_id))) is not None:
        session.expire(loaded)
    if batch.events:
        connection.execute(_INSERT_EVENTS, [_event_values(batch.session_id, seq, o, batch.at) for seq, o in batch.events])
    if batch.actions:
        connection.execute(_INSERT_ACTIONS, {"session_id": batch.session_id, "first_step": batch.first_step,
                                             "actions": batch.actions})
    if batch.checkpoint is not None:
        step, seq, data = batch.checkpoint
        session.merge(LiveCheckpointRow(session_id=batch.session_id, step=step, seq=seq, data=data, created_at=batch.at))
        session.flush()


@cache
def _advance(columns: tuple[str, ...]) -> Update:
    """A batch's UPDATE of its session row for these columns, guarded by the lease and the log's end."""
    c = SESSIONS.c
    return update(SESSIONS).where(c.id == bindparam("w_id"), c.lease_owner == bindparam("w_owner"),
                                  c.step == bindparam("w_step"), c.n_events == bindparam("w_seq")
                                  ).values({k: bindparam(f"v_{k}") for k in columns})


def take_lease(*, session: Session, session_id: str, owner: str, seconds: float) -> str | None:
    """Hold the session for `owner`; the holder's name instead if another live process holds it."""
    row = session.scalar(select(LiveSessionRow).where(LiveSessionRow.id == session_id).with_for_update())
    now = utcnow()
    if (row.lease_owner not in (None, owner) and row.lease_until is not None and row.lease_until > now
            and _holder_alive(row.lease_owner)):
        return row.lease_owner
    row.lease_owner, row.lease_until = owner, now + timedelta(seconds=seconds)
    return None
