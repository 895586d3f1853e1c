"""Exported live sessions replayed and judged: the one place that joins a press log to the press models.

`analysis.live.press_models` fits numbers; `study` knows how a session runs and what is right in
a scene. `decisions_for` takes the rows of live_sessions.csv and live_events.csv (or the
same rows from the database), rebuilds each session from its seed and settings, replays it
through its stored events (study.robot.press_judging.judge_log: the credit of every press
is checked against the stored one, and the learner's probabilities at each credited
decision against the logged ones) and returns each session's training decisions as
`analysis.live.press_models.Decisions`:

- y_t: the sign of the +1 / -1 presses credited to decision t, 0 for none. A decision
  credited with a +4 is left out (COACH's +4 reinforces a long history, not the one
  decision credited), as is one credited with presses of both signs that cancel;
- q_t and e_t = sum_b pi(b|s_t) q(s_t, b), pi the policy decision t's action was drawn from;
- only train-mode decisions that a press could still be credited to (not the last few of a
  bout: study.robot.press_judging.credit_lag).

Used by `coachlab report --study robot --models` and `--study live`; not a command.
"""

from __future__ import annotations

import json
from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from server.reports.sources import ReportError

SESSION_COLUMNS = ("session_id", "algorithm", "seed", "step", "agent_config", "robot_config", "limit_step")
EVENT_COLUMNS = ("session_id", "seq", "step", "kind", "value", "x", "y", "mode", "credited_step", "probs")
PROBS_TOLERANCE = 1e-5
"""The log keeps probabilities to 6 decimals."""


@dataclass(frozen=True)
class Wanted:
    """A session to judge: who trained it and what they taught."""

    session_id: str
    participant_id: str
    behavior: str


def _cell(row: Mapping, column: str) -> str:
    from analysis.load import text_cell

    return text_cell(row.get(column))


def _int(row: Mapping, column: str, where: str) -> int | None:
    from analysis.load import number_cell

    text = _cell(row, column)
    return None if text == "" else int(number_cell(text, column, where))


def _float(row: Mapping, column: str, where: str) -> float | None:
    from analysis.load import number_cell

    text = _cell(row, column)
    return None if text == "" else number_cell(text, column, where)


def _session(row: Mapping, where: str):
    """The LiveSession as it was created, from its exported row (server.live.store.build)."""
    from server.live.store import build
    from server.live.tables import LiveSessionRow

    try:
        stored = LiveSessionRow(algorithm=_cell(row, "algorithm"), seed=_int(row, "seed", where),
                                agent_config=json.loads(_cell(row, "agent_config") or "{}"),
                                robot_config=json.loads(_cell(row, "robot_config") or "{}"),
                                limit_step=_int(row, "limit_step", where))
        return build(stored)
    except (ValueError, TypeError) as exc:
        raise ReportError(f"{where}: {exc}") from None


def _events(rows: Sequence[Mapping], where: str):
    """The stored log as study.live.replay takes it, and each press's logged probabilities."""
    from study.live import Event
    from study.live.replay import LoggedEvent

    log, probs = [], []
    for row in rows:
        at = f"{where}, event {_cell(row, 'seq')}"
        kind, step = _cell(row, "kind"), _int(row, "step", at)
        if kind.startswith("place_"):
            event = Event(kind, x=_float(row, "x", at), y=_float(row, "y", at))
        else:
            event = Event(kind, value=_float(row, "value", at), mode=_cell(row, "mode") or None)
        log.append(LoggedEvent(step, event, _int(row, "credited_step", at)))
        if kind == "feedback":
            text = _cell(row, "probs")
            probs.append(json.loads(text) if text else None)
    return log, probs


def _probs_differ(judged, logged) -> int | None:
    """The step of the first press whose replayed probabilities are not the logged ones, or None."""
    for press, stored in zip(judged.presses, logged):
        if (press.probs is None) != (stored is None):
            return press.step
        if stored is not None and (len(stored) != len(press.probs) or
                                   max(abs(a - b) for a, b in zip(stored, press.probs)) > PROBS_TOLERANCE):
            return press.step
    return None


def _decisions(wanted: Wanted, algorithm: str, judged):
    import numpy as np

    from analysis.live.press_models import Decisions

    n = len(judged.action)
    signed, plus4, mixed = np.zeros(n), np.zeros(n, bool), np.zeros(n, bool)
    counts = {"presses": 0, "plus4": 0, "uncredited": 0}
    for press in judged.presses:
        if press.credited_step is None:
            counts["uncredited"] += 1
            continue
        k = press.credited_step - 1
        if press.value == 4.0:
            counts["plus4"] += 1
            plus4[k] = True
            continue
        counts["presses"] += 1
        if signed[k] != 0 and np.sign(signed[k]) != np.sign(press.value):
            mixed[k] = True
        signed[k] += press.value
    keep = judged.train & judged.creditable & ~plus4 & ~(mixed & (signed == 0))
    counts["decisions"] = int(keep.sum())
    counts["left_out_decisions"] = int(n - keep.sum())
    rows = np.flatnonzero(keep)
    quality = judged.quality[rows, judged.action[rows]]
    expected = np.sum(judged.probs[rows] * judged.quality[rows], axis=1)
    return Decisions(wanted.participant_id, algorithm, np.sign(signed[rows]), quality, expected, counts)


def decisions_for(sessions: Sequence[Mapping], events: Sequence[Mapping], wanted: Sequence[Wanted],
                  source: str = "live_sessions.csv", on_session=None) -> tuple[list, dict[str, str]]:
    """The wanted sessions' decisions, and why each session that could not be judged was left out
    (participant id -> reason: no session, not in the export, the replay disagrees with its log, no
    press); `on_session()` hears of each session done (a progress bar)."""
    from analysis.load import DataError, require_columns
    from study.robot.press_judging import judge_log
    from study.robot.trainers import TARGETS

    try:
        require_columns(list(sessions), SESSION_COLUMNS, source)
        if events:
            require_columns(list(events), EVENT_COLUMNS, "live_events.csv")
    except DataError as exc:
        raise ReportError(str(exc)) from None
    by_id = {_cell(r, "session_id"): r for r in sessions}
    logs: dict[str, list] = defaultdict(list)
    for row in events:
        logs[_cell(row, "session_id")].append(row)
    out, left_out = [], {}
    for w in wanted:
        if on_session is not None:
            on_session()
        row = by_id.get(w.session_id)
        if not w.session_id:
            left_out[w.participant_id] = "no training session"
            continue
        if row is None:
            left_out[w.participant_id] = f"session {w.session_id} is not in {source}"
            continue
        if w.behavior not in TARGETS:
            raise ReportError(f"unknown behaviour {w.behavior!r}; known: {', '.join(TARGETS)}")
        where = f"{source}, session {w.session_id}"
        ordered = sorted(logs.get(w.session_id, []), key=lambda r: _int(r, "seq", where))
        log, probs = _events(ordered, where)
        session = _session(row, where)
        judged = judge_log(session, log, _int(row, "step", where) or 0, TARGETS[w.behavior])
        if judged.mismatch is not None:
            left_out[w.participant_id] = f"the replay of session {w.session_id} differs from its log at {judged.mismatch}"
            continue
        differs = _probs_differ(judged, probs)
        if differs is not None:
            left_out[w.participant_id] = (f"the replay of session {w.session_id} gives other probabilities than "
                                          f"its log at step {differs}")
            continue
        decisions = _decisions(w, _cell(row, "algorithm"), judged)
        if not decisions.counts["presses"]:
            left_out[w.participant_id] = f"no +1 or -1 press credited to a decision in session {w.session_id}"
            continue
        out.append(decisions)
    return out, left_out


def press_section(wanted: Sequence[Wanted], *, csv: str | None, database_url: str | None, alpha: float):
    """Replay and judge the wanted sessions, fit the press models: a report's section (with a progress bar)."""
    import sys
    from functools import partial

    from tqdm import tqdm

    from analysis.live.press_models_report import (
        build_press_models,
        press_models_figure,
        press_models_html,
        press_models_json,
        press_models_markdown,
    )
    from server.reports.output import Section
    from server.reports.sources import live_rows

    sessions, events = live_rows(csv=csv, database_url=database_url)
    with tqdm(total=len(wanted), unit="session", desc="replaying", file=sys.stderr, disable=None) as bar:
        people, left_out = decisions_for(sessions, events, wanted, on_session=lambda: bar.update(1),
                                         source="live_sessions.csv")
    report = build_press_models(people, alpha=alpha, left_out=left_out)
    return Section("models", partial(press_models_markdown, report), partial(press_models_json, report),
                   partial(press_models_html, report), partial(press_models_figure, report), "press_models")
