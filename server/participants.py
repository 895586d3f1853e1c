"""Registering participants: balanced, race-safe condition assignment and resume."""

from __future__ import annotations

import hashlib
import math
import random
import re
import secrets
from collections import Counter
from dataclasses import asdict, dataclass, fields
from datetime import datetime, timedelta

from sqlalchemy import bindparam, func, insert, or_, select
from sqlalchemy.orm import Session

from server.db import lock_assignment, utcnow
from server.errors import (ALREADY_PARTICIPATED, BAD_TOKEN, OTHER_PARTICIPANT, WEAK_TOKEN, Conflict, Forbidden, Invalid,
                           Unauthorized)
from server.models import Participant, Response
from server.schemas import Registration
from study.protocol import Protocol

CODE_ALPHABET = "ABCDEFGHJKLMNPQRSTUVWXYZ23456789"  # no 0/O, 1/I: codes get typed by hand


TOKEN_RE = re.compile(r"[A-Za-z0-9_-]{32,128}")
TOKEN_MIN_BITS = 100
"""A page-made token (43 random URL-safe characters) carries about 180 bits by this measure,
a random 32-character one at least 120; "a" * 32 carries none."""


def hash_token(token: str) -> str:
    return hashlib.sha256(token.encode()).hexdigest()


def random_enough(token: str) -> bool:
    """URL-safe, 32-128 characters, and not visibly patterned: its length times the Shannon
    entropy of its characters is at least TOKEN_MIN_BITS (a screen against "a" * 32 or "abab...",
    not a proof of randomness)."""
    if not TOKEN_RE.fullmatch(token):
        return False
    counts = Counter(token).values()
    bits = -sum(n * math.log2(n / len(token)) for n in counts)
    return bits >= TOKEN_MIN_BITS


def _counting(active_minutes: float):
    """Who holds a place in the balance: completed, or started within the active window."""
    cutoff = utcnow() - timedelta(minutes=active_minutes)
    return or_(Participant.status == "completed", (Participant.status == "active") & (Participant.started_at >= cutoff))


def balance_counts(*, session: Session, protocol: Protocol, active_minutes: float) -> dict[str, int]:
    """Completed plus recently started participants per condition (the balance target)."""
    rows = session.execute(select(Participant.condition, func.count()).where(_counting(active_minutes))
                           .group_by(Participant.condition))
    counts = dict.fromkeys(protocol.conditions, 0)
    counts.update({c: n for c, n in rows if c in counts})
    return counts


@dataclass(frozen=True)
class Seat:
    """A participant's place in the study: what the participant routes read and answer with."""

    id: str
    condition: str
    prior_label: str
    platform: str
    worker_id: str | None
    n_responses: int
    shown_index: int | None
    shown_at: datetime | None
    completion_code: str


# Statements built once: SQLAlchemy then reuses their compiled form on every request.
P = Participant.__table__
SEAT = select(*(P.c[f.name] for f in fields(Seat))).where(P.c.token_hash == bindparam("token_hash"))
SEAT_LOCKED = SEAT.with_for_update()
WORKER_SEEN = select(P.c.id).where(P.c.platform == bindparam("platform"), P.c.worker_id == bindparam("worker_id"))
INSERT = insert(P)


def register(*, session: Session, body: Registration, token: str | None, protocol: Protocol,
             active_minutes: float, rng: random.Random) -> tuple[Seat, str, bool]:
    """A new participant (created=True), or the one this token already belongs to.

    The page makes its token itself and stores it before the first request, so a
    registration whose answer was lost can be retried and lands on the same row.
    The assignment lock comes first: registrations are decided one after the other.
    """
    lock_assignment(session)
    mine = find_by_token(session=session, token=token) if token else None
    if mine is not None and (mine.platform, mine.worker_id) == (body.platform, body.worker_id):
        return mine, token, False
    conn = session.connection()
    if body.worker_id is not None:
        if conn.execute(WORKER_SEEN, {"platform": body.platform, "worker_id": body.worker_id}).first():
            raise Conflict(ALREADY_PARTICIPATED)
    if mine is not None:
        raise Forbidden(OTHER_PARTICIPANT)
    if token is not None and not random_enough(token):
        raise Invalid(WEAK_TOKEN)
    # registrations batched into one transaction share one count (see server.transactions)
    counts = session.info.get("balance") or balance_counts(session=session, protocol=protocol, active_minutes=active_minutes)
    fewest = min(counts.values())
    condition = rng.choice(sorted(c for c, n in counts.items() if n == fewest))
    token = token or secrets.token_urlsafe(32)
    seat = Seat(id=secrets.token_hex(8), condition=condition, prior_label=protocol.conditions[condition].prior_label,
                platform=body.platform, worker_id=body.worker_id, n_responses=0, shown_index=None, shown_at=None,
                completion_code="".join(secrets.choice(CODE_ALPHABET) for _ in range(10)))
    conn.execute(INSERT, {**asdict(seat), "token_hash": hash_token(token), "assignment_id": body.assignment_id,
                          "hit_id": body.hit_id, "study_id": body.study_id, "session_id": body.session_id,
                          "status": "active", "started_at": utcnow()})
    session.info["balance"] = {**counts, condition: counts[condition] + 1}
    return seat, token, True


def find_by_token(*, session: Session, token: str, lock: bool = False) -> Seat | None:
    """The token's participant; `lock` holds its row until commit (PostgreSQL: FOR UPDATE)."""
    row = session.connection().execute(SEAT_LOCKED if lock else SEAT, {"token_hash": hash_token(token)}).first()
    return Seat(*row) if row is not None else None


def authorise(*, session: Session, participant_id: str, token: str | None, lock: bool = False) -> Seat:
    """The participant the path names, if the bearer token is theirs (401 unknown, 403 someone else's).

    With `lock` its row stays locked until commit, so one participant's answers are decided in turn."""
    seat = find_by_token(session=session, token=token, lock=lock) if token else None
    if seat is None:
        raise Unauthorized(BAD_TOKEN)
    if seat.id != participant_id:
        raise Forbidden(OTHER_PARTICIPANT)
    return seat


def summary(*, session: Session, protocol: Protocol, active_minutes: float) -> dict:
    """Per condition: started, completed, active (holding a place) and abandoned (the rest);
    and the number of responses stored."""
    holding = _counting(active_minutes)
    rows = session.execute(select(
        Participant.condition,
        func.count(),
        func.count().filter(Participant.status == "completed"),
        func.count().filter(holding & (Participant.status != "completed")),
    ).group_by(Participant.condition))
    out = {c: {"started": 0, "completed": 0, "active": 0, "abandoned": 0} for c in protocol.conditions}
    for condition, started, completed, active in rows:
        out[condition] = {"started": started, "completed": completed, "active": active,
                          "abandoned": started - completed - active}
    return {"conditions": out, "responses": session.scalar(select(func.count()).select_from(Response))}
