"""The live sessions as the researcher's tidy rows (admin API, `coachlab export`); columns: docs/live.md."""

from __future__ import annotations

import json

from sqlalchemy import Select, select
from sqlalchemy.orm import Session

from server.core.db import utcnow
from server.core.export import iso_time
from server.live.tables import LiveEventRow, LiveSessionRow

SESSION_COLUMNS = ["session_id", "algorithm", "seed", "label", "created_at", "updated_at", "step", "t", "paused",
                   "mode", "feedback_plus1", "feedback_plus4", "feedback_minus1", "events", "agent_config", "limit_step",
                   "reading", "robot_config"]
EVENT_COLUMNS = ["session_id", "seq", "step", "t", "kind", "value", "x", "y", "heading", "mode", "credited_step",
                 "trace", "probs", "shares", "received_at"]
DT = 0.033  # simulated seconds per decision (TurtleBotEnv's default)


def _blank(v):
    return "" if v is None else v


def session_rows_from(session: Session, ids: Select | None = None) -> list[dict]:
    """Every session's row; `ids`: a query of the session ids to keep (a robot study's own)."""
    query = select(LiveSessionRow).order_by(LiveSessionRow.created_at, LiveSessionRow.id)
    rows = []
    for s in session.scalars(query if ids is None else query.where(LiveSessionRow.id.in_(ids))):
        rows.append({"session_id": s.id, "algorithm": s.algorithm, "seed": s.seed, "label": s.label or "",
                     "created_at": iso_time(s.created_at), "updated_at": iso_time(s.updated_at), "step": s.step,
                     "t": round(s.t, 3), "paused": int(s.paused), "mode": s.mode, "feedback_plus1": s.n_plus1,
                     "feedback_plus4": s.n_plus4, "feedback_minus1": s.n_minus1, "events": s.n_events,
                     "agent_config": json.dumps(s.agent_config, sort_keys=True), "limit_step": _blank(s.limit_step),
                     "reading": s.reading, "robot_config": json.dumps(s.robot_config or {}, sort_keys=True)})
    return rows


def event_rows_from(session: Session, ids: Select | None = None) -> list[dict]:
    """Every session's events in order; `ids` as in session_rows_from."""
    query = select(LiveEventRow).order_by(LiveEventRow.session_id, LiveEventRow.seq)
    rows = []
    for e in session.scalars(query if ids is None else query.where(LiveEventRow.session_id.in_(ids))):
        rows.append({"session_id": e.session_id, "seq": e.seq, "step": e.step, "t": round(e.step * DT, 3),
                     "kind": e.kind, "value": "" if e.value is None else int(e.value), "x": _blank(e.x),
                     "y": _blank(e.y), "heading": _blank(e.heading), "mode": e.mode or "",
                     "credited_step": _blank(e.credited_step), "trace": _blank(e.trace),
                     "probs": "" if e.probs is None else json.dumps(e.probs),
                     "shares": "" if e.shares is None else json.dumps(e.shares), "received_at": iso_time(e.received_at)})
    return rows


EXPORTS = {"live_sessions.csv": (session_rows_from, SESSION_COLUMNS), "live_events.csv": (event_rows_from, EVENT_COLUMNS)}


def summaries_from(session: Session) -> list[dict]:
    """Every session for the admin listing, newest first."""
    now = utcnow()
    out = []
    for s in session.scalars(select(LiveSessionRow).order_by(LiveSessionRow.created_at.desc())):
        out.append({"session_id": s.id, "algorithm": s.algorithm, "step": s.step, "t": round(s.t, 3),
                    "paused": s.paused, "mode": s.mode,
                    "feedback": {"+1": s.n_plus1, "+4": s.n_plus4, "-1": s.n_minus1}, "seed": s.seed,
                    "label": s.label, "created_at": iso_time(s.created_at), "updated_at": iso_time(s.updated_at),
                    "events": s.n_events, "driven": s.lease_until is not None and s.lease_until > now})
    return out
