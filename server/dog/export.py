"""The dog study's exports: its answers, participants and forms as tidy rows, and its facts.

`response_rows` and `participant_rows` are also what `coachlab report --database-url`
reads, so the analysis sees exactly what a CSV export holds. The study's facts (its
conditions, measured trial, slider range and planned tests: `Protocol.facts()`) are
kept in the database by the server at start-up and exported as `study.json`.
"""

from __future__ import annotations

import json

from sqlalchemy import func, select
from sqlalchemy.orm import Session, sessionmaker

from server.core.db import lock_assignment
from server.core.export import iso_time, read_database, to_csv, worker_hash
from server.participants.forms import (
    CHECK,
    FORM_COLUMNS,
    QUESTIONNAIRE,
    answer_rows_from,
    check_attempts,
)
from server.participants.tables import Participant, Response, StudyMeta
from server.studies.tables import Study

RESPONSE_COLUMNS = [
    "participant_id", "platform", "condition", "prior_label", "phase", "episode", "step",
    "state_x", "state_y", "action", "next_x", "next_y", "value", "touched",
    "shown_at", "answered_at", "latency_ms", "trial_index", "cohort", "study",
]
PARTICIPANT_COLUMNS = [
    "participant_id", "platform", "worker_hash", "assignment_id", "hit_id", "study_id", "session_id",
    "condition", "prior_label", "status", "started_at", "completed_at", "completion_code", "n_responses",
    "cohort", "comprehension_attempts", "study",
]
STUDY_KEY = "study"
def response_rows_from(session: Session, study: str = "dog") -> list[dict]:
    query = (select(Response, Participant).join(Participant).where(Participant.study == study)
             .order_by(Response.participant_id, Response.trial_index))
    rows = []
    for r, p in session.execute(query):
        rows.append({
            "participant_id": p.id, "platform": p.platform, "cohort": p.cohort, "condition": r.condition, "prior_label": p.prior_label,
            "phase": r.phase, "episode": r.episode, "step": r.step, "state_x": r.state[0], "state_y": r.state[1],
            "action": r.action, "next_x": r.next_state[0], "next_y": r.next_state[1], "value": r.value,
            "touched": int(r.touched), "shown_at": iso_time(r.shown_at), "answered_at": iso_time(r.answered_at),
            "latency_ms": "" if r.client_ms is None else r.client_ms, "trial_index": r.trial_index, "study": p.study,
        })
    return rows


def participant_rows_from(session: Session, study: str = "dog") -> list[dict]:
    salt = session.get(StudyMeta, "export_salt").value
    attempts = check_attempts(session)
    rows = []
    for p in session.scalars(select(Participant).where(Participant.study == study)
                             .order_by(Participant.started_at, Participant.id)):
        rows.append({
            "participant_id": p.id, "platform": p.platform, "cohort": p.cohort,
            "worker_hash": worker_hash(p.worker_id, salt),
            "assignment_id": p.assignment_id or "", "hit_id": p.hit_id or "", "study_id": p.study_id or "",
            "session_id": p.session_id or "", "condition": p.condition, "prior_label": p.prior_label,
            "status": p.status, "started_at": iso_time(p.started_at), "completed_at": iso_time(p.completed_at),
            "completion_code": p.completion_code, "n_responses": p.n_responses,
            "comprehension_attempts": attempts.get(p.id, 0), "study": p.study,
        })
    return rows


def questionnaire_rows_from(session: Session, study: str = "dog") -> list[dict]:
    return answer_rows_from(session, QUESTIONNAIRE, study=study)


def comprehension_rows_from(session: Session, study: str = "dog") -> list[dict]:
    return answer_rows_from(session, CHECK, study=study)


class FactsConflict(ValueError):
    """The database holds participants of a study whose facts differ from the protocol's."""


def facts_conflict(session: Session, facts: dict) -> str | None:
    """Why `facts` cannot replace the stored ones, or None. The facts say how the answers
    are analysed (conditions, the measured trial, the slider, the planned tests), so once
    a participant has joined, serving another protocol on the same database would make
    the export describe their answers wrongly. Texts are not facts: rewording is fine."""
    stored, facts = study_facts_from(session), json.loads(json.dumps(facts))  # as stored: tuples become lists
    if stored is None or stored == facts:
        return None
    joined = session.scalar(select(func.count()).select_from(Participant).where(Participant.study == "dog"))
    if not joined:
        return None
    changed = sorted(k for k in set(stored) | set(facts) if stored.get(k) != facts.get(k))
    return (f"this database holds {joined} participant(s) of a dog study whose protocol differs in "
            f"{', '.join(changed)}: serve it with that protocol again, or give the new one a new --database-url")


def save_study_facts(session_factory: sessionmaker[Session], facts: dict) -> None:
    """Keep the served protocol's facts in the database (each worker writes the same, one at a time)."""
    with session_factory() as session, session.begin():
        lock_assignment(session)
        if (why := facts_conflict(session, facts)) is not None:
            raise FactsConflict(why)
        session.merge(StudyMeta(key=STUDY_KEY, value=json.dumps(facts, sort_keys=True)))
        study = session.get(Study, "dog")  # the default dog study's: what study.json exports
        if study is not None:
            study.facts = json.loads(json.dumps(facts))


def study_facts_from(session: Session, study: str = "dog") -> dict | None:
    """The study's facts (server.studies), or None for a study whose protocol no server has served yet."""
    row = session.get(Study, study)
    return row.facts if row is not None else None


def response_rows(*, database_url: str) -> list[dict]:
    return read_database(database_url, response_rows_from)


def participant_rows(*, database_url: str) -> list[dict]:
    return read_database(database_url, participant_rows_from)


def study_facts(*, database_url: str) -> dict | None:
    return read_database(database_url, study_facts_from)


EXPORTS = {  # file name -> (rows from a session, columns)
    "responses.csv": (response_rows_from, RESPONSE_COLUMNS),
    "participants.csv": (participant_rows_from, PARTICIPANT_COLUMNS),
    "questionnaire.csv": (questionnaire_rows_from, FORM_COLUMNS),
    "comprehension.csv": (comprehension_rows_from, FORM_COLUMNS),
}


def export_files(*, database_url: str, exports: dict | None = None) -> dict[str, tuple[str, int]]:
    """Every export file's text and its row count, `study.json` included (rows: 0), read in one transaction.

    `exports`: the files to write (default EXPORTS; the CLI adds the live sessions' and the robot study's)."""
    def read(session: Session) -> dict[str, tuple[str, int]]:
        files = {}
        for name, (rows_from, columns) in (exports or EXPORTS).items():
            rows = rows_from(session)
            files[name] = (to_csv(rows, columns), len(rows))
        facts = study_facts_from(session)
        if facts is not None:
            files["study.json"] = (json.dumps(facts, indent=2, sort_keys=True) + "\n", 0)
        return files

    return read_database(database_url, read)


