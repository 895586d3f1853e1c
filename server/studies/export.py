"""A study's export files: its kind's CSV files, each row with the study's slug, and its facts (study.json)."""

from __future__ import annotations

import json

from sqlalchemy import select
from sqlalchemy.orm import Session

from server.core.export import to_csv
from server.dog import export as dog_export
from server.robot_study import export as robot_export
from server.studies.service import DEFAULT_STUDIES, get_study
from server.studies.tables import Study


def _of_study(rows_from):
    return lambda session, slug: rows_from(session, study=slug)


EXPORTS = {kind: {name: (_of_study(rows_from), columns) for name, (rows_from, columns) in exports.items()}
           for kind, exports in {"dog": dog_export.EXPORTS,
                                 "robot": {**robot_export.EXPORTS, **robot_export.LIVE_EXPORTS}}.items()}
"""A study's kind -> its export files (the names `coachlab export` writes), each (rows(session, slug), columns).
A robot study's hold its participants' live sessions and their events too (live_sessions.csv and
live_events.csv: the live sessions' files of the whole database, only these sessions' rows)."""


def study_files(session: Session, slug: str) -> dict[str, tuple[str, int]]:
    """Every export file of the study: name -> (text, rows); study.json (rows 0) once a server has served it."""
    study = get_study(session=session, slug=slug)
    files = {}
    for name, (rows_from, columns) in EXPORTS[study.kind].items():
        rows = rows_from(session, slug)
        files[name] = (to_csv(rows, columns), len(rows))
    if study.facts is not None:
        files["study.json"] = (json.dumps(study.facts, indent=2, sort_keys=True) + "\n", 0)
    return files


def other_studies(session: Session) -> list[str]:
    """The slugs of every study but the default ones, oldest first."""
    return list(session.scalars(select(Study.slug).where(Study.slug.not_in(list(DEFAULT_STUDIES)))
                                .order_by(Study.created_at, Study.slug)))
