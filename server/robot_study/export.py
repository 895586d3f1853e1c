"""The robot study as the researcher's tidy rows: one per participant, their training curves, their answers.

`robot_participants.csv` (columns: docs/robot-study.md) joins each participant's run with
what their training session's stored presses say (study.robot_study.measures);
`robot_curves.csv` has one row per point of each training curve; `robot_questionnaire.csv`
the questionnaire's answers. `coachlab report --study robot` reads the first two.
"""

from __future__ import annotations

import json
from collections import defaultdict

from sqlalchemy import Select, select, union
from sqlalchemy.orm import Session

from server.core.export import iso_time, worker_hash
from server.live import export as live_export
from server.live.tables import LiveEventRow
from server.participants.forms import FORM_COLUMNS, QUESTIONNAIRE, answer_rows_from
from server.participants.tables import Participant, StudyMeta
from server.robot_study.tables import RobotRun, RobotTestEpisode
from study.robot.turtlebot import DT
from study.robot_study.measures import summarize

PARTICIPANT_COLUMNS = [
    "participant_id", "platform", "worker_hash", "cohort", "status", "phase", "algorithm", "behavior",
    "started_at", "completed_at", "budget_seconds", "score", "test_successes", "test_episodes",
    "feedback_plus1", "feedback_plus4", "feedback_minus1", "feedback_total", "feedback_per_minute",
    "double_share", "feedback_trend", "feedback_bins", "curve_final", "curve_error",
    "training_session_id", "practice_session_id", "completion_code", "study",
]
CURVE_COLUMNS = ["participant_id", "algorithm", "behavior", "cohort", "status", "t", "step", "success", "study"]


def _blank(v, digits: int = 6):
    return "" if v is None else round(v, digits) if isinstance(v, float) else v


def _presses(session: Session) -> dict[str, list[tuple[int, float]]]:
    """Training session id -> its presses (step, value), in order."""
    out = defaultdict(list)
    query = (select(LiveEventRow.session_id, LiveEventRow.step, LiveEventRow.value)
             .join(RobotRun, RobotRun.training_session_id == LiveEventRow.session_id)
             .where(LiveEventRow.kind == "feedback").order_by(LiveEventRow.session_id, LiveEventRow.seq))
    for session_id, step, value in session.execute(query):
        out[session_id].append((step, value))
    return out


def participant_rows_from(session: Session, study: str = "robot") -> list[dict]:
    salt = session.get(StudyMeta, "export_salt").value
    presses = _presses(session)
    wins = defaultdict(int)
    for pid, success in session.execute(select(RobotTestEpisode.participant_id, RobotTestEpisode.success)):
        wins[pid] += bool(success)
    rows = []
    query = (select(Participant, RobotRun).join(RobotRun).where(Participant.study == study)
             .order_by(Participant.started_at, Participant.id))
    for p, run in session.execute(query):
        trained = run.training_session_id is not None and run.phase not in ("practice", "training")
        fb = summarize(presses.get(run.training_session_id, []), dt=DT, limit_step=run.budget_step) if trained else None
        rows.append({
            "participant_id": p.id, "platform": p.platform, "worker_hash": worker_hash(p.worker_id, salt),
            "cohort": p.cohort, "status": p.status, "phase": run.phase, "algorithm": p.condition,
            "behavior": run.behavior, "started_at": iso_time(p.started_at), "completed_at": iso_time(p.completed_at),
            "budget_seconds": round(run.budget_step * DT, 3), "score": _blank(run.score),
            "test_successes": wins[p.id] if run.score is not None else "", "test_episodes": run.test_episodes,
            "feedback_plus1": fb.plus1 if fb else "", "feedback_plus4": fb.plus4 if fb else "",
            "feedback_minus1": fb.minus1 if fb else "", "feedback_total": fb.total if fb else "",
            "feedback_per_minute": _blank(fb.per_minute) if fb else "",
            "double_share": _blank(fb.double_share) if fb else "", "feedback_trend": _blank(fb.trend) if fb else "",
            "feedback_bins": json.dumps([round(b, 3) for b in fb.bins]) if fb else "",
            "curve_final": run.curve[-1]["success"] if run.curve else "", "curve_error": run.curve_error or "",
            "training_session_id": run.training_session_id or "", "practice_session_id": run.practice_session_id,
            "completion_code": p.completion_code, "study": p.study,
        })
    return rows


def curve_rows_from(session: Session, study: str = "robot") -> list[dict]:
    rows = []
    query = (select(Participant, RobotRun).join(RobotRun).where(RobotRun.curve.is_not(None), Participant.study == study)
             .order_by(Participant.started_at, Participant.id))
    for p, run in session.execute(query):
        for point in run.curve:
            rows.append({"participant_id": p.id, "algorithm": p.condition, "behavior": run.behavior,
                         "cohort": p.cohort, "status": p.status, "t": point["t"], "step": point["step"],
                         "success": point["success"], "study": p.study})
    return rows


def session_ids(study: str) -> Select:
    """The ids of the live sessions of the study's participants (practice and training), as a query."""
    runs = select(RobotRun.practice_session_id.label("id"), RobotRun.training_session_id.label("other")).join(
        Participant, Participant.id == RobotRun.participant_id).where(Participant.study == study).subquery()
    return union(select(runs.c.id), select(runs.c.other).where(runs.c.other.is_not(None)))


def questionnaire_rows_from(session: Session, study: str = "robot") -> list[dict]:
    return answer_rows_from(session, QUESTIONNAIRE, study=study)


EXPORTS = {
    "robot_participants.csv": (participant_rows_from, PARTICIPANT_COLUMNS),
    "robot_curves.csv": (curve_rows_from, CURVE_COLUMNS),
    "robot_questionnaire.csv": (questionnaire_rows_from, FORM_COLUMNS),
}


def _sessions_of(rows_from):
    return lambda session, study="robot": rows_from(session, ids=session_ids(study))


LIVE_EXPORTS = {name: (_sessions_of(rows_from), columns) for name, (rows_from, columns) in live_export.EXPORTS.items()}
"""The live sessions' files (server.live.export) of one robot study: its participants' sessions only,
each file with the same columns as the whole database's."""
