"""Alembic: a database made by the first schema keeps its rows and gains the cohort, forms and facts."""

from __future__ import annotations

import json

import pytest
from alembic import command
from sqlalchemy import text
from sqlalchemy.exc import IntegrityError

from server.core.db import make_engine
from server.core.migrate import migrate, upgrade
from study.dog.protocol import Protocol


def _to(engine, revision: str, step=command.upgrade) -> None:
    migrate(engine, revision, step)


def test_0002_marks_earlier_participants_live_and_keeps_their_answers(fresh_database_url):
    engine = make_engine(fresh_database_url)
    try:
        _to(engine, "0001")
        with engine.begin() as conn:
            conn.execute(text(
                "INSERT INTO participants (id, token_hash, platform, condition, prior_label, status, started_at, "
                "completion_code, n_responses) VALUES ('p1', 'h', 'direct', 'steady', 'alright', 'active', "
                "CURRENT_TIMESTAMP, 'CODE', 1)"))
            conn.execute(text(
                "INSERT INTO responses (participant_id, trial_index, condition, phase, episode, step, state, action, "
                "next_state, value, touched, answered_at) VALUES ('p1', 0, 'steady', 'tutorial', 0, 0, '[1, 0]', 'up', "
                "'[1, 1]', 12.5, true, CURRENT_TIMESTAMP)"))
        upgrade(engine)
        facts = json.dumps(Protocol().facts())
        assert len(facts) > 256  # more than the first schema's study_meta could hold
        with engine.begin() as conn:
            assert conn.execute(text("SELECT cohort FROM participants")).scalar_one() == "live"
            assert conn.execute(text("SELECT value FROM responses")).scalar_one() == 12.5
            conn.execute(text("INSERT INTO study_meta (key, value) VALUES ('study', :v)"), {"v": facts})
            conn.execute(text("INSERT INTO form_answers (participant_id, form, attempt, item, answer, answered_at) "
                              "VALUES ('p1', 'questionnaire', 1, 'strategy', 'praise', CURRENT_TIMESTAMP)"))
        with engine.begin() as conn:
            conn.execute(text("DELETE FROM study_meta WHERE key = 'study'"))  # too long for the first schema
        _to(engine, "0001", command.downgrade)  # and back down
        with engine.begin() as conn:
            assert "cohort" not in [c for c in conn.execute(text("SELECT * FROM participants")).keys()]
            assert conn.execute(text("SELECT id FROM participants")).scalar_one() == "p1"
    finally:
        engine.dispose()


def test_export_of_an_older_schema_says_to_migrate_and_changes_nothing(fresh_database_url, tmp_path, capsys):
    from server.cli import main

    engine = make_engine(fresh_database_url)
    try:
        _to(engine, "0001")
        with engine.connect() as conn:
            before = conn.execute(text("SELECT version_num FROM alembic_version")).scalars().all()
    finally:
        engine.dispose()
    assert main(["export", "--database-url", fresh_database_url, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "has an older schema" in err and "coachlab serve --database-url" in err
    engine = make_engine(fresh_database_url)
    try:
        with engine.connect() as conn:
            assert conn.execute(text("SELECT version_num FROM alembic_version")).scalars().all() == before
    finally:
        engine.dispose()
    assert not (tmp_path / "out").exists()


def test_0004_makes_the_default_studies_and_gives_every_participant_its_study(fresh_database_url):
    """A database of the schema before studies (today's main: live_0002) keeps every row; its participants
    belong to the default studies `dog` and `robot`, which hold the stored dog facts and exclude each other."""
    engine = make_engine(fresh_database_url)
    facts = Protocol().facts()
    try:
        _to(engine, "live_0002")
        with engine.begin() as conn:
            for pid, study, worker in (("d1", "dog", "w1"), ("r1", "robot", "w2")):
                conn.execute(text(
                    "INSERT INTO participants (id, token_hash, platform, worker_id, study, condition, prior_label, "
                    "status, started_at, completion_code, n_responses, cohort) VALUES (:id, :h, 'prolific', :w, :s, "
                    "'steady', 'alright', 'active', CURRENT_TIMESTAMP, 'CODE', 1, 'live')"),
                    {"id": pid, "h": f"h{pid}", "w": worker, "s": study})
            conn.execute(text(
                "INSERT INTO responses (participant_id, trial_index, condition, phase, episode, step, state, action, "
                "next_state, value, touched, answered_at) VALUES ('d1', 0, 'steady', 'tutorial', 0, 0, '[1, 0]', 'up', "
                "'[1, 1]', 12.5, true, CURRENT_TIMESTAMP)"))
            conn.execute(text("INSERT INTO study_meta (key, value) VALUES ('study', :v)"), {"v": json.dumps(facts)})
        upgrade(engine)
        with engine.begin() as conn:
            assert conn.execute(text("SELECT value FROM responses")).scalar_one() == 12.5
            assert dict(conn.execute(text("SELECT id, study FROM participants")).all()) == {"d1": "dog", "r1": "robot"}
            rows = {r.slug: r for r in conn.execute(text("SELECT * FROM studies"))}
            assert sorted(rows) == ["dog", "robot"]
            assert [rows[s].kind for s in ("dog", "robot")] == ["dog", "robot"]
            assert {rows[s].status for s in rows} == {"open"}
            load = (lambda v: v if isinstance(v, (dict, list)) or v is None else json.loads(v))
            assert load(rows["dog"].facts) == json.loads(json.dumps(facts))
            assert load(rows["dog"].exclude_studies) == ["robot"] and load(rows["robot"].exclude_studies) == ["dog"]
            assert rows["dog"].opened_at is not None
        with engine.begin() as conn:  # a worker takes part once per study now (the exclusions are the code's)
            conn.execute(text("INSERT INTO studies (slug, kind, title, status, exclude_studies, created_at) "
                              "VALUES ('dog-2', 'dog', '', 'draft', '[]', CURRENT_TIMESTAMP)"))
            conn.execute(text(
                "INSERT INTO participants (id, token_hash, platform, worker_id, study, condition, prior_label, status, "
                "started_at, completion_code, n_responses, cohort) VALUES ('d2', 'hd2', 'prolific', 'w1', 'dog-2', "
                "'steady', 'alright', 'active', CURRENT_TIMESTAMP, 'CODE', 0, 'live')"))
        with pytest.raises(IntegrityError), engine.begin() as conn:  # but twice in one study is refused
            conn.execute(text(
                "INSERT INTO participants (id, token_hash, platform, worker_id, study, condition, prior_label, status, "
                "started_at, completion_code, n_responses, cohort) VALUES ('d3', 'hd3', 'prolific', 'w1', 'dog', "
                "'steady', 'alright', 'active', CURRENT_TIMESTAMP, 'CODE', 0, 'live')"))
        with pytest.raises(IntegrityError), engine.begin() as conn:  # and a participant's study must exist
            conn.execute(text(
                "INSERT INTO participants (id, token_hash, platform, worker_id, study, condition, prior_label, status, "
                "started_at, completion_code, n_responses, cohort) VALUES ('d4', 'hd4', 'direct', NULL, 'nowhere', "
                "'steady', 'alright', 'active', CURRENT_TIMESTAMP, 'CODE', 0, 'live')"))
        with engine.begin() as conn:
            conn.execute(text("DELETE FROM participants WHERE id = 'd2'"))
        _to(engine, "live_0002", command.downgrade)
        with engine.begin() as conn:
            assert conn.execute(text("SELECT value FROM responses")).scalar_one() == 12.5
            assert conn.execute(text("SELECT count(*) FROM participants")).scalar_one() == 2
    finally:
        engine.dispose()
