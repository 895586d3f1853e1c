"""Registering participants: balanced, race-safe condition assignment and resume."""

from __future__ import annotations

import hashlib
import random
import secrets
from datetime import timedelta

from sqlalchemy import func, or_, select
from sqlalchemy.orm import Session

from server.db import lock_assignment, utcnow
from server.errors import ALREADY_PARTICIPATED, Conflict
from server.models import Participant, Response
from server.schemas import Registration
from study.protocol import Protocol

CODE_ALPHABET = "ABCDEFGHJKLMNPQRSTUVWXYZ23456789"  # no 0/O, 1/I: codes get typed by hand


def hash_token(token: str) -> str:
    return hashlib.sha256(token.encode()).hexdigest()


def balance_counts(*, session: Session, protocol: Protocol, active_minutes: float) -> dict[str, int]:
    """Completed plus recently started participants per condition (the balance target)."""
    cutoff = utcnow() - timedelta(minutes=active_minutes)
    counting = or_(Participant.status == "completed", (Participant.status == "active") & (Participant.started_at >= cutoff))
    rows = session.execute(select(Participant.condition, func.count()).where(counting).group_by(Participant.condition))
    counts = dict.fromkeys(protocol.conditions, 0)
    counts.update({c: n for c, n in rows if c in counts})
    return counts


def register(*, session: Session, body: Registration, token: str | None, protocol: Protocol,
             active_minutes: float, rng: random.Random) -> tuple[Participant, str, bool]:
    """A new participant (token, created=True), or the same one again when its token comes along.

    The assignment lock is taken before looking for the worker, so two registrations of
    one worker (or sixty of many) are decided one after the other.
    """
    lock_assignment(session)
    if body.worker_id is not None:
        existing = session.scalar(select(Participant).where(Participant.platform == body.platform, Participant.worker_id == body.worker_id))
        if existing is not None:
            if token is not None and secrets.compare_digest(hash_token(token), existing.token_hash):
                return existing, token, False
            raise Conflict(ALREADY_PARTICIPATED)
    counts = balance_counts(session=session, protocol=protocol, active_minutes=active_minutes)
    fewest = min(counts.values())
    condition = rng.choice(sorted(c for c, n in counts.items() if n == fewest))
    token = secrets.token_urlsafe(32)
    participant = Participant(
        id=secrets.token_hex(8),
        token_hash=hash_token(token),
        platform=body.platform,
        worker_id=body.worker_id,
        assignment_id=body.assignment_id,
        hit_id=body.hit_id,
        study_id=body.study_id,
        session_id=body.session_id,
        condition=condition,
        prior_label=protocol.conditions[condition].prior_label,
        status="active",
        started_at=utcnow(),
        completion_code="".join(secrets.choice(CODE_ALPHABET) for _ in range(10)),
        n_responses=0,
    )
    session.add(participant)
    session.flush()
    return participant, token, True


def find_by_token(*, session: Session, token: str) -> Participant | None:
    return session.scalar(select(Participant).where(Participant.token_hash == hash_token(token)))


def summary(*, session: Session, protocol: Protocol, active_minutes: float) -> dict:
    """Per condition: started, completed, active (started recently) and abandoned (the rest);
    and the number of responses stored."""
    cutoff = utcnow() - timedelta(minutes=active_minutes)
    out = {c: {"started": 0, "completed": 0, "active": 0, "abandoned": 0} for c in protocol.conditions}
    for participant in session.scalars(select(Participant)):
        row = out.setdefault(participant.condition, {"started": 0, "completed": 0, "active": 0, "abandoned": 0})
        row["started"] += 1
        if participant.status == "completed":
            row["completed"] += 1
        elif participant.started_at >= cutoff:
            row["active"] += 1
        else:
            row["abandoned"] += 1
    return {"conditions": out, "responses": session.scalar(select(func.count()).select_from(Response))}
