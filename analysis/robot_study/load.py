"""Exported robot-study rows to what the report analyses: per participant, the final score, the
feedback rate and its trend, and the training curve.

Rows come from `robot_participants.csv` and `robot_curves.csv` (or the same rows read from
the database). One behaviour is analysed at a time, and one cohort (live by default: pilot
and synthetic participants are counted and left out); by default only participants who
completed the study, others with a final score counted as excluded. A missing column, a
score outside 0..1 or a behaviour that is not there raises DataError with one line.
"""

from __future__ import annotations

import json
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from analysis.facts import DataError
from analysis.load import number_cell, read_csv, require_columns, text_cell

PARTICIPANT_COLUMNS = ("participant_id", "algorithm", "behavior", "cohort", "status", "score",
                       "feedback_per_minute", "feedback_trend", "double_share", "feedback_bins")
CURVE_COLUMNS = ("participant_id", "t", "success")

__all__ = ["RobotParticipant", "RobotSample", "robot_sample", "load_robot_csv", "DataError"]


@dataclass(frozen=True)
class RobotParticipant:
    participant_id: str
    algorithm: str
    score: float
    per_minute: float | None
    trend: float | None
    double_share: float | None
    bins: tuple[float, ...]
    curve: tuple[tuple[float, float], ...]
    """(t, success share on the probe set), in time order; empty while not measured."""


@dataclass(frozen=True)
class RobotSample:
    behavior: str
    participants: tuple[RobotParticipant, ...]
    algorithms: tuple[str, ...]
    status: str | None = "completed"
    excluded: int = 0
    cohort: str | None = "live"
    left_out: Mapping[str, int] = field(default_factory=dict)

    def of(self, algorithm: str) -> list[RobotParticipant]:
        return [p for p in self.participants if p.algorithm == algorithm]


def _maybe(cell: Any, column: str, where: str) -> float | None:
    return None if text_cell(cell) == "" else number_cell(cell, column, where)


def robot_sample(rows: list[Mapping[str, Any]], curves: list[Mapping[str, Any]], *, behavior: str | None = None,
                 keep_status: str | None = "completed", cohort: str | None = "live",
                 source: str = "robot_participants.csv") -> RobotSample:
    """The participants to analyse (see the module docstring); `behavior` None: the only one there."""
    require_columns(rows, PARTICIPANT_COLUMNS, source)
    scored = [r for r in rows if text_cell(r["score"]) != ""]
    behaviors = sorted({text_cell(r["behavior"]) for r in scored})
    if behavior is None:
        if len(behaviors) > 1:
            raise DataError(f"{source}: several behaviours ({', '.join(behaviors)}): choose one with --behavior")
        behavior = behaviors[0] if behaviors else text_cell(rows[0]["behavior"])
    elif behavior not in behaviors:
        raise DataError(f"{source}: no participant with a score taught {behavior!r}")
    scored = [r for r in scored if text_cell(r["behavior"]) == behavior]
    left_out = Counter(text_cell(r["cohort"]) for r in scored if cohort is not None and text_cell(r["cohort"]) != cohort)
    scored = [r for r in scored if cohort is None or text_cell(r["cohort"]) == cohort]
    kept = [r for r in scored if keep_status is None or text_cell(r["status"]) == keep_status]
    points: dict[str, list[tuple[float, float]]] = {}
    if curves:
        require_columns(curves, CURVE_COLUMNS, "robot_curves.csv")
    for i, c in enumerate(curves, 2):
        where = f"robot_curves.csv line {i}"
        points.setdefault(text_cell(c["participant_id"]), []).append((number_cell(c["t"], "t", where),
                                                                   number_cell(c["success"], "success", where)))
    out = []
    for i, r in enumerate(kept, 2):
        where = f"{source}, participant {text_cell(r['participant_id'])}"
        score = number_cell(r["score"], "score", where)
        if not 0.0 <= score <= 1.0:
            raise DataError(f"{where}: score {score} is not a share between 0 and 1")
        bins = tuple(json.loads(text_cell(r["feedback_bins"]))) if text_cell(r["feedback_bins"]) else ()
        pid = text_cell(r["participant_id"])
        out.append(RobotParticipant(pid, text_cell(r["algorithm"]), score,
                                    _maybe(r["feedback_per_minute"], "feedback_per_minute", where),
                                    _maybe(r["feedback_trend"], "feedback_trend", where),
                                    _maybe(r["double_share"], "double_share", where), bins,
                                    tuple(sorted(points.get(pid, ())))))
    order = {"coach": 0, "tamer": 1}
    algorithms = tuple(sorted({p.algorithm for p in out} | {"coach", "tamer"}, key=lambda a: (order.get(a, 2), a)))
    return RobotSample(behavior, tuple(out), algorithms, keep_status, len(scored) - len(kept), cohort, dict(left_out))


def load_robot_csv(path: str | Path, curves: str | Path | None = None, **kw) -> RobotSample:
    """robot_participants.csv and (default: beside it) robot_curves.csv, if there."""
    path = Path(path)
    beside = path.with_name("robot_curves.csv")
    curve_rows = read_csv(curves) if curves is not None else read_csv(beside) if beside.exists() else []
    return robot_sample(read_csv(path), curve_rows, source=path.name, **kw)
