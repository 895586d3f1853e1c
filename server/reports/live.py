"""The press models of live sessions alone, one row per session of a live export
(analysis.live.press_models_report; the sessions replayed by server.reports.presses)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path

from server.reports.output import Page, Written, write_report
from server.reports.sources import ReportError, csv_rows, live_rows

PRESS_STEM = "press_models"


@dataclass(frozen=True)
class LiveReport:
    """What `coachlab report live` was asked for (docs/live.md)."""

    behavior: str
    """What the sessions taught (study.robot.trainers.TARGETS)."""
    csv: str | None = None
    """live_sessions.csv of an export; None: read `database_url`."""
    database_url: str | None = None
    sessions: tuple[str, ...] = ()
    """Only these sessions (empty: every session with presses)."""
    alpha: float = 0.05
    out: str | None = None
    fmt: str = "md"


def write_live_report(asked: LiveReport) -> Written:
    """The press models of the asked sessions: checked, replayed, fitted, rendered and (with `out`) written."""
    from analysis.live.press_models_report import (
        LivePage,
        live_html,
        live_json,
        live_markdown,
    )
    from server.reports.presses import Wanted, press_section
    from study.robot.trainers import TARGETS

    if not 0 < asked.alpha < 1:
        raise ReportError(f"--alpha must be between 0 and 1, not {asked.alpha:g}")
    if asked.behavior not in TARGETS:
        raise ReportError(f"--behavior {asked.behavior!r}: not a behaviour; known: {', '.join(TARGETS)}")
    sessions = csv_rows(asked.csv) if asked.csv else live_rows(csv=None, database_url=asked.database_url)[0]
    ids = [str(r.get("session_id", "")).strip() for r in sessions]
    for sid in asked.sessions:
        if sid not in ids:
            raise ReportError(f"--session {sid}: no such session in the export")
    picked = list(asked.sessions) or ids
    section = press_section([Wanted(sid, sid, asked.behavior) for sid in picked], csv=asked.csv,
                            database_url=asked.database_url, alpha=asked.alpha)
    page = LivePage(asked.behavior, len(picked), Path(asked.csv).name if asked.csv else asked.database_url)
    # the page is the section: its figure is the page's, drawn once
    return write_report(Page(partial(live_markdown, page), partial(live_json, page), partial(live_html, page),
                             section.figure, PRESS_STEM), fmt=asked.fmt, out=asked.out,
                        section=replace(section, figure=None))
