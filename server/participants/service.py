"""Registering participants: balanced, race-safe condition assignment and resume.

Every study's participants share one table (`study`: the study's slug, server.studies), so
the rules about who may take part hold across them: a worker takes part once per study,
and not at all in a study that excludes one they took part in (`excluded`; the two default
studies exclude each other). Balance is counted within a study and a cohort."""

from __future__ import annotations

import dataclasses
import hashlib
import math
import random
import re
import secrets
from collections import Counter
from collections.abc import Iterable, Mapping
from datetime import datetime, timedelta

from sqlalchemy import bindparam, func, or_, select, update
from sqlalchemy.orm import Session

from server.core.db import lock_assignment, transaction_memo, utcnow
from server.core.errors import (
    ALREADY_PARTICIPATED,
    OTHER_PARTICIPANT,
    OTHER_STUDY,
    STUDY_CLOSED,
    STUDY_NOT_STARTED,
    STUDY_PAUSED,
    WEAK_TOKEN,
    Conflict,
    Forbidden,
    Invalid,
)
from server.participants.schemas import Done, Registration
from server.participants.tables import Participant, Response

CODE_ALPHABET = "ABCDEFGHJKLMNPQRSTUVWXYZ23456789"  # no 0/O, 1/I: codes get typed by hand
PARTICIPANTS = Participant.__table__


@dataclasses.dataclass(frozen=True, slots=True)
class ParticipantRecord:
    """A participant's row as read, the columns of `server.participants.tables.Participant`: what
    `find_by_token`, `register` and `server.core.deps.participant_of` give every caller.

    A plain copy, not an ORM object: read by one Core statement, without the ORM's loading and
    identity map (the answer path reads one per answer). Changes to the row are statements of
    their own (`complete`, `server.dog.responses.record_response`); a function that changes it
    returns the record as it now stands."""

    id: str
    token_hash: str
    platform: str
    worker_id: str | None
    assignment_id: str | None
    hit_id: str | None
    study_id: str | None
    session_id: str | None
    study: str
    condition: str
    cohort: str
    prior_label: str
    status: str
    started_at: datetime
    completed_at: datetime | None
    completion_code: str
    n_responses: int
    shown_index: int | None
    shown_at: datetime | None


TOKEN_RE = re.compile(r"[A-Za-z0-9_-]{32,128}")
TOKEN_MIN_BITS = 100
"""A page-made token (43 random URL-safe characters) carries about 180 bits by this measure,
a random 32-character one at least 120; "a" * 32 carries none."""


def random_enough(token: str) -> bool:
    """URL-safe, 32-128 characters, and not visibly patterned: its length times the Shannon
    entropy of its characters is at least TOKEN_MIN_BITS (a screen against "a" * 32 or "abab...",
    not a proof of randomness)."""
    if not TOKEN_RE.fullmatch(token):
        return False
    bits = -sum(n * math.log2(n / len(token)) for n in Counter(token).values())
    return bits >= TOKEN_MIN_BITS


def hash_token(token: str) -> str:
    return hashlib.sha256(token.encode()).hexdigest()


def holding(active_minutes: float):
    """Who holds a place in the balance: completed, or started within the active window."""
    cutoff = utcnow() - timedelta(minutes=active_minutes)
    return or_(Participant.status == "completed", (Participant.status == "active") & (Participant.started_at >= cutoff))


COHORTS = ("live", "pilot", "synthetic")
"""In order of marking: a participant gets the more marked of the link's and the server's cohort."""


def cohort_of(requested: str | None, server_default: str) -> str:
    """The link may mark a participant pilot or synthetic, never unmark a pilot server's."""
    return max(requested or "live", server_default, key=COHORTS.index)


def same_place(participant: ParticipantRecord, body: Registration) -> bool:
    """Whether a registration comes from where the participant took part: the same platform and
    worker and, on MTurk the same assignment, on Prolific the same session. Only then may a
    stored token resume (a worker on a new assignment must not get the old completion code)."""
    if (participant.platform, participant.worker_id) != (body.platform, body.worker_id):
        return False
    if body.platform == "mturk":
        return participant.assignment_id == body.assignment_id
    if body.platform == "prolific":
        return participant.session_id == body.session_id
    return True


def balance_counts(*, session: Session, conditions: Iterable[str], active_minutes: float, cohort: str = "live",
                   study: str = "dog") -> dict[str, int]:
    """Completed plus recently started participants per condition (the balance target), within a study
    and a cohort: a pilot run leaves the live study's balance alone."""
    rows = session.execute(select(Participant.condition, func.count())
                           .where(holding(active_minutes), Participant.cohort == cohort, Participant.study == study)
                           .group_by(Participant.condition))
    counts = dict.fromkeys(conditions, 0)
    counts.update({c: n for c, n in rows if c in counts})
    return counts


def took_part(session: Session, body: Registration, studies: Iterable[str]) -> bool:
    """Whether the body's worker took part in any of these studies (a direct link's anonymous visitor never did)."""
    return body.worker_id is not None and session.scalar(select(Participant.id).where(
        Participant.platform == body.platform, Participant.worker_id == body.worker_id,
        Participant.study.in_(list(studies))).limit(1)) is not None


NEW_REFUSED = {"draft": STUDY_NOT_STARTED, "paused": STUDY_PAUSED, "closed": STUDY_CLOSED}
"""A study's status -> why it takes no new participants (open: it does)."""


def check_status(status: str, resuming: ParticipantRecord | None) -> None:
    """Conflict if a study of this status refuses this registration: a new participant unless it is open;
    a returning one only once it is closed, and then only if they have not finished (the finished
    see their completion code again)."""
    if resuming is None:
        if status in NEW_REFUSED:
            raise Conflict(NEW_REFUSED[status])
    elif status == "closed" and resuming.status != "completed":
        raise Conflict(STUDY_CLOSED)


def eligibility(*, session: Session, body: Registration, token: str | None, study: str = "dog",
                excluded: Iterable[str] = (), status: str = "open") -> str:
    """Asked before consent: "resume" (the token's own participant of this study, same place), "new", or
    Conflict(ALREADY_PARTICIPATED) for a worker who took part already (e.g. on another assignment) in this
    study or one it excludes."""
    mine = find_by_token(session=session, token=token) if token else None
    if mine is not None and same_place(mine, body) and mine.study == study:
        check_status(status, mine)
        return "resume"
    if took_part(session, body, [study, *excluded]):
        raise Conflict(ALREADY_PARTICIPATED)
    check_status(status, None)
    return "new"


def register(*, session: Session, body: Registration, token: str | None, conditions: Mapping[str, str],
             active_minutes: float, rng: random.Random, cohort: str = "live", study: str = "dog",
             excluded: Iterable[str] = (), status: str = "open") -> tuple[ParticipantRecord, str, bool]:
    """A new participant (created=True), or the one this token already belongs to.

    `conditions`: the study's conditions and what each participant is told (the dog's prior label).
    `excluded`: the studies whose participants may not take part in this one; `status`: the study's
    (check_status).

    The page makes its token itself and stores it before the first request, so a
    registration whose answer was lost can be retried and lands on the same row.
    The assignment lock comes first: registrations are decided one after the other.
    """
    lock_assignment(session)
    pending = _registering(session)
    with session.no_autoflush:  # this transaction's registrations are in `pending`: flushed together at commit
        mine = (pending.get(hash_token(token)) or find_by_token(session=session, token=token)) if token else None
        if mine is not None and same_place(mine, body) and mine.study == study:
            check_status(status, mine)
            return mine, token, False
        if _took_part_pending(pending.values(), body, [study, *excluded]) or took_part(session, body, [study, *excluded]):
            raise Conflict(ALREADY_PARTICIPATED)
    if mine is not None:
        raise Forbidden(OTHER_PARTICIPANT if mine.study == study else OTHER_STUDY)
    check_status(status, None)
    if token is not None and not random_enough(token):
        raise Invalid(WEAK_TOKEN)
    cohort = cohort_of(body.cohort, cohort)
    counts = _batch_balance(session, conditions, active_minutes, cohort, study)
    fewest = min(counts.values())
    condition = rng.choice(sorted(c for c, n in counts.items() if n == fewest))
    token = token or secrets.token_urlsafe(32)
    participant = ParticipantRecord(
        id=secrets.token_hex(8),
        token_hash=hash_token(token),
        platform=body.platform,
        worker_id=body.worker_id,
        assignment_id=body.assignment_id,
        hit_id=body.hit_id,
        study_id=body.study_id,
        session_id=body.session_id,
        study=study,
        condition=condition,
        cohort=cohort,
        prior_label=conditions[condition],
        status="active",
        started_at=utcnow(),
        completed_at=None,
        completion_code="".join(secrets.choice(CODE_ALPHABET) for _ in range(10)),
        n_responses=0,
        shown_index=None,
        shown_at=None,
    )
    # flushed at commit with its batch, or by a later query outside register() that could see it (autoflush)
    session.add(Participant(**dataclasses.asdict(participant)))
    _registering(session)[participant.token_hash] = participant  # the transaction has begun by now
    counts[condition] += 1
    return participant, token, True


def _registering(session: Session) -> dict[str, ParticipantRecord]:
    """This transaction's registrations not flushed yet, by token hash. A batched transaction
    (server.core.transactions) registers many: looking them up here instead of letting each
    query autoflush the one before turns a round trip per registration into one INSERT for all."""
    return transaction_memo(session, "registering")


def _took_part_pending(pending: Iterable[ParticipantRecord], body: Registration, studies: Iterable[str]) -> bool:
    """took_part, among this transaction's registrations not flushed yet."""
    wanted = set(studies)
    return body.worker_id is not None and any(
        (p.platform, p.worker_id) == (body.platform, body.worker_id) and p.study in wanted for p in pending)


def _batch_balance(session: Session, conditions: Mapping[str, str], active_minutes: float, cohort: str,
                   study: str) -> dict[str, int]:
    """balance_counts, counted once per transaction: the registrations batched into it
    (server.core.transactions) add theirs as they go, and decide in turn under the assignment lock.
    A participant completing in the same instant counts from the next transaction on, as one
    completing in a concurrent transaction always did."""
    transaction = session.get_transaction()  # None: nothing begun yet, so nothing to share (counted afresh)
    key = (transaction, tuple(conditions), active_minutes, cohort, study)
    cached = session.info.setdefault("balance", {})
    if transaction is None or key not in cached:
        cached[key] = balance_counts(session=session, conditions=conditions, active_minutes=active_minutes,
                                     cohort=cohort, study=study)
    return cached[key]


def completion(participant: ParticipantRecord, prolific_completion_url: str | None) -> Done:
    """The end of the path: the completion code, and where the platform takes it (Prolific's link, MTurk's assignment)."""
    return Done(completion_code=participant.completion_code,
                redirect_url=prolific_completion_url if participant.platform == "prolific" else None,
                assignment_id=participant.assignment_id if participant.platform == "mturk" else None)


_BY_TOKEN = {False: select(PARTICIPANTS).where(PARTICIPANTS.c.token_hash == bindparam("token_hash"))}
_BY_TOKEN[True] = _BY_TOKEN[False].with_for_update()
"""find_by_token's queries, built once: building a statement and its cache key cost more than running
it (a py-spy profile of the answer path)."""


def find_by_token(*, session: Session, token: str, lock: bool = False) -> ParticipantRecord | None:
    """The token's participant; `lock` holds its row until commit (PostgreSQL: FOR UPDATE). A registration
    not flushed yet is found too (the Session flushes before the query runs); so is the row
    prepare_batch read and locked for this job."""
    token_hash = hash_token(token)
    prepared = session.info.get("prepared")
    if prepared is not None and token_hash in prepared:  # locked: as good for a lookup without `lock`
        return prepared[token_hash]
    row = session.execute(_BY_TOKEN[lock], {"token_hash": token_hash}).first()
    return None if row is None else ParticipantRecord(**row._asdict())


_BY_TOKENS = (select(PARTICIPANTS).where(PARTICIPANTS.c.token_hash.in_(bindparam("hashes", expanding=True)))
              .order_by(PARTICIPANTS.c.id).with_for_update())


def prepare_batch(*, session: Session, calls: list[dict]) -> list[dict[str, ParticipantRecord | None] | None]:
    """For a batched transaction (server.core.transactions): the participant each call's token names (an
    answer's, a form's, a registration's), read and locked by one query for the whole batch instead of one
    per call, as find_by_token(lock=True) would.

    Only for a call whose token and participant no other call of the batch names: a call before it
    could have changed that participant's row since it was read. The rows are locked in id order,
    the order every batch locks in."""
    ids, tokens = Counter(c.get("participant_id") for c in calls), Counter(c.get("token") for c in calls)
    mine = [c.get("token") is not None and tokens[c["token"]] == 1
            and (c.get("participant_id") is None or ids[c["participant_id"]] == 1) for c in calls]
    hashes = {i: hash_token(c["token"]) for i, c in enumerate(calls) if mine[i]}
    if not hashes:
        return [None] * len(calls)
    found = {row.token_hash: ParticipantRecord(**row._asdict())
             for row in session.execute(_BY_TOKENS, {"hashes": sorted(set(hashes.values()))})}
    return [{hashes[i]: found.get(hashes[i])} if i in hashes else None for i in range(len(calls))]


def complete(*, session: Session, participant_id: str, at: datetime) -> None:
    """Mark the participant completed at `at`."""
    session.execute(update(PARTICIPANTS).where(PARTICIPANTS.c.id == participant_id)
                    .values(status="completed", completed_at=at))


def summary(*, session: Session, conditions: Iterable[str], active_minutes: float, study: str = "dog") -> dict:
    """Per condition of a study: started, completed, active (holding a place) and abandoned (the rest);
    the number of responses stored, and the study's participants per cohort."""
    counting = holding(active_minutes)
    rows = session.execute(select(
        Participant.condition,
        func.count(),
        func.count().filter(Participant.status == "completed"),
        func.count().filter(counting & (Participant.status != "completed")),
    ).where(Participant.study == study).group_by(Participant.condition))
    out = {c: {"started": 0, "completed": 0, "active": 0, "abandoned": 0} for c in conditions}
    for condition, started, completed, active in rows:
        out[condition] = {"started": started, "completed": completed, "active": active,
                          "abandoned": started - completed - active}
    cohorts = dict.fromkeys(COHORTS, 0)
    cohorts.update(session.execute(select(Participant.cohort, func.count()).where(Participant.study == study)
                                   .group_by(Participant.cohort)).all())
    responses = session.scalar(select(func.count()).select_from(Response).join(Participant)
                               .where(Participant.study == study))
    return {"conditions": out, "responses": responses,
            "cohorts": cohorts}
