"""A study's monitor: its balance, who is in it now and where, who dropped out, failed checks and answers.

`monitor` is one read transaction of a few grouped queries over the study's participants; only the
participants who have not finished are read one by one (the finished ones only as counts and
times), so a study's 10,000 finished participants cost a few aggregate rows
(tests/bench/bench_monitor.py measures it).

A participant who has not finished is *present* while they were seen within the study's inactivity
time (the protocol's `inactive_minutes`, 10 minutes where the protocol sets none) and *dropped out*
after it. Seen: registering, a trial shown, an answer or a form answer (the dog study), and for the
robot study the run's phase changes and the live session's batches too.

`fingerprint` is what the event stream (routes.py) polls: one cheap aggregate row that changes
whenever any of the above does.
"""

from __future__ import annotations

import statistics
from collections.abc import Iterable
from datetime import datetime, timedelta, timezone

from sqlalchemy import and_, false, func, select
from sqlalchemy.orm import Session

from server.core.db import utcnow
from server.live.tables import LiveSessionRow
from server.participants.forms import DONE_ITEM
from server.participants.tables import FormAnswer, Participant
from server.robot_study.tables import RobotRun, RobotTestEpisode
from server.studies import service
from server.studies.service import StudyProtocols

DEFAULT_INACTIVE_MINUTES = 10.0
ACTIVE = "active"
"""A participant's status until they complete (server.participants): the unfinished, found by (study, status)."""
TABLE_ROWS = 200
"""The comprehension failures and questionnaire answers shown: the newest this many (the export has all)."""


def inactive_minutes(protocol) -> float:
    """The protocol's inactivity time, or the default."""
    value = getattr(protocol, "inactive_minutes", None)
    return float(value) if value is not None else DEFAULT_INACTIVE_MINUTES


def _aware(t: datetime | None) -> datetime | None:
    return t if t is None or t.tzinfo is not None else t.replace(tzinfo=timezone.utc)


def _latest(*times: datetime | None) -> datetime:
    return max(_aware(t) for t in times if t is not None)


def seconds_between(session: Session, start, end):
    """SQL for the seconds from `start` to `end` (two timestamp columns), on this session's backend."""
    if session.get_bind().dialect.name == "sqlite":
        return (func.julianday(end) - func.julianday(start)) * 86400.0
    return func.extract("epoch", end - start)


def medians(rows: Iterable[tuple[str, str, float]]) -> tuple[float | None, dict]:
    """(overall median, {cohort: {condition: median}}) of completion seconds from (cohort, condition, seconds)."""
    every, by = [], {}
    for cohort, condition, seconds in rows:
        every.append(float(seconds))
        by.setdefault(cohort, {}).setdefault(condition, []).append(float(seconds))
    rounded = lambda xs: round(statistics.median(xs), 3)  # noqa: E731
    return (rounded(every) if every else None,
            {c: {k: rounded(v) for k, v in conditions.items()} for c, conditions in by.items()})


class Medians:
    """Each study's medians of completion time, kept while its completed counts stay the same: a finished
    participant's time never changes, so the same completed counts per cohort and condition are the same
    participants and the same medians (one per app: `app.state.medians`)."""

    def __init__(self) -> None:
        self._kept: dict[str, tuple[tuple, tuple[float | None, dict]]] = {}

    def of(self, session: Session, slug: str, counts: dict) -> tuple[float | None, dict]:
        key = tuple(sorted((cohort, condition, n["completed"]) for cohort, by in counts.items()
                           for condition, n in by.items()))
        kept = self._kept.get(slug)
        if kept is None or kept[0] != key:
            kept = self._kept[slug] = (key, medians(session.execute(
                select(Participant.cohort, Participant.condition,
                       seconds_between(session, Participant.started_at, Participant.completed_at))
                .where(Participant.study == slug, Participant.status == "completed"))))
        return kept[1]


def _unfinished(session: Session, slug: str) -> list:
    """The study's unfinished participants, each with their last form answer's time (`form_seen`)."""
    form_seen = (select(func.max(FormAnswer.answered_at)).where(FormAnswer.participant_id == Participant.id)
                 .correlate(Participant).scalar_subquery())
    return list(session.execute(select(
        Participant.id, Participant.condition, Participant.cohort, Participant.started_at, Participant.shown_at,
        Participant.n_responses, form_seen.label("form_seen")).where(Participant.study == slug,
                                                                       Participant.status == ACTIVE)))


def _dog_where(row, trials: dict) -> dict:
    n = len(trials.get(row.condition, ()))
    k = row.n_responses
    screen = "trials" if k < n else "questionnaire"
    if k == 0 and row.shown_at is None:
        screen = "instructions"
    phase = trials[row.condition][k].phase if k < n else None
    return {"screen": screen, "phase": phase, "trial": min(k + 1, n) if k < n else k, "trials": n,
            "live_session_id": None, "live_step": None}


def _robot_runs(session: Session, slug: str) -> dict[str, tuple]:
    """participant -> (phase, live session id, its step, seen, test episodes done, of)."""
    live = LiveSessionRow.__table__
    session_of = func.coalesce(RobotRun.training_session_id, RobotRun.practice_session_id)
    done = (select(RobotTestEpisode.participant_id, func.count().label("n")).group_by(RobotTestEpisode.participant_id)
            .subquery())
    rows = session.execute(
        select(RobotRun.participant_id, RobotRun.phase, RobotRun.practice_session_id, RobotRun.training_session_id,
               live.c.step, live.c.updated_at, RobotRun.updated_at, func.coalesce(done.c.n, 0), RobotRun.test_episodes)
        .join(Participant, Participant.id == RobotRun.participant_id)
        .outerjoin(live, live.c.id == session_of)
        .outerjoin(done, done.c.participant_id == RobotRun.participant_id)
        .where(Participant.study == slug, Participant.status == ACTIVE))
    return {r[0]: r[1:] for r in rows}


def _robot_where(run: tuple | None) -> tuple[dict, list]:
    if run is None:
        return {"screen": "instructions", "phase": None, "trial": None, "trials": None, "live_session_id": None,
                "live_step": None}, []
    phase, practice, training, step, live_seen, run_seen, tests_done, tests = run
    session_id = training if training is not None else practice
    out = {"screen": phase, "phase": phase, "trial": None, "trials": None,
           "live_session_id": session_id if phase in ("practice", "training") else None,
           "live_step": step if phase in ("practice", "training") else None}
    if phase == "testing":
        out["trial"], out["trials"] = min(tests_done + 1, tests), tests
    return out, [live_seen, run_seen]


def _table(session: Session, slug: str, form: str, only_wrong: bool) -> tuple[list[dict], bool]:
    """The newest TABLE_ROWS of the study's answers to `form` (only the wrong ones: `only_wrong`), oldest first,
    and whether there are more. Wrong answers are few: they are walked newest first in their own partial index
    (ix_form_answers_wrong). Questionnaire answers are many: on SQLite the study's participants are then an IN
    on an expression no index serves, so the newest answers are walked backwards by id until enough are found,
    rather than every answer of the study found through the participants' index and sorted; PostgreSQL's
    planner weighs both ways itself (the expression there makes it join every answer to every participant
    while its statistics are not yet gathered)."""
    studys = select(Participant.id).where(Participant.study == slug)
    if only_wrong:
        where = [FormAnswer.participant_id.in_(studys), FormAnswer.form == form,
                 FormAnswer.correct == false()]  # as ix_form_answers_wrong's WHERE
    else:
        of = FormAnswer.participant_id
        if session.get_bind().dialect.name == "sqlite":
            of = func.coalesce(of, of)
        where = [of.in_(studys), FormAnswer.form == form, FormAnswer.item != DONE_ITEM]
    rows = session.execute(
        select(FormAnswer.participant_id, FormAnswer.attempt, FormAnswer.item, FormAnswer.answer, FormAnswer.answered_at)
        .where(*where).order_by(FormAnswer.id.desc()).limit(TABLE_ROWS + 1))
    out = [{"participant_id": p, **({"attempt": a} if form == "comprehension" else {}), "item": i, "answer": text,
            "at": _aware(at)} for p, a, i, text, at in rows]
    return out[:TABLE_ROWS][::-1], len(out) > TABLE_ROWS


def monitor(*, session: Session, slug: str, studies: StudyProtocols, active_minutes: float,
            kept: Medians | None = None, now: datetime | None = None) -> dict:
    """The study's monitor (schemas.Monitor); NotFound for an unknown slug. `kept`: the app's Medians (None:
    computed afresh)."""
    study = service.get_study(session=session, slug=slug)
    served = studies.served(study)
    now = _aware(now or utcnow())
    limit = inactive_minutes(served.protocol)
    counts = service.counts(session=session, active_minutes=active_minutes, slug=slug).get(slug, {})
    median, by = (kept or Medians()).of(session, slug, counts)
    runs = _robot_runs(session, slug) if study.kind == "robot" else {}
    present, dropped = [], []
    for row in _unfinished(session, slug):
        if study.kind == "dog":
            where, seen = _dog_where(row, served.trials), []
        else:
            where, seen = _robot_where(runs.get(row.id))
        last = _latest(row.started_at, row.shown_at, row.form_seen, *seen)
        person = {"participant_id": row.id, "condition": row.condition, "cohort": row.cohort, **where,
                  "last_seen": last, "idle_seconds": round(max((now - last).total_seconds(), 0.0), 1)}
        (present if now - last <= timedelta(minutes=limit) else dropped).append(person)
    present.sort(key=lambda p: p["last_seen"], reverse=True)
    dropped.sort(key=lambda p: p["last_seen"], reverse=True)
    failures, more_failures = _table(session, slug, "comprehension", only_wrong=True)
    answers, more_answers = _table(session, slug, "questionnaire", only_wrong=False)
    return {"study": slug, "kind": study.kind, "status": study.status, "at": now, "inactive_minutes": limit,
            "counts": counts, "median_seconds": median, "median_seconds_by": by,
            "present": present, "dropped": dropped, "dropped_count": len(dropped),
            "comprehension_failures": failures, "comprehension_failures_more": more_failures,
            "questionnaire": answers, "questionnaire_more": more_answers}


def fingerprint(*, session: Session, slug: str) -> tuple:
    """One row that changes with any progress in the study: registrations, completions, and the unfinished
    participants' answers, trials shown and form answers, the robot study's phases and live sessions' steps
    (what `monitor` reads). A finished participant changes nothing more, so only the unfinished are read."""
    mine, unfinished = Participant.study == slug, (Participant.study == slug) & (Participant.status == ACTIVE)
    people = session.execute(select(func.count(), func.count().filter(Participant.status == "completed"))
                             .where(mine)).one()
    progress = session.execute(select(func.coalesce(func.sum(Participant.n_responses), 0), func.max(Participant.shown_at),
                                      func.max(Participant.started_at)).where(unfinished)).one()
    forms = session.scalar(select(func.count()).select_from(FormAnswer).where(
        FormAnswer.participant_id.in_(select(Participant.id).where(unfinished))))
    robot = session.execute(
        select(func.max(RobotRun.updated_at), func.coalesce(func.sum(LiveSessionRow.step), 0))
        .join(Participant, Participant.id == RobotRun.participant_id)
        .outerjoin(LiveSessionRow, and_(LiveSessionRow.id == func.coalesce(RobotRun.training_session_id,
                                                                             RobotRun.practice_session_id)))
        .where(unfinished)).one()
    status = service.get_study(session=session, slug=slug).status
    return (*people, *progress, forms, *robot, status)
