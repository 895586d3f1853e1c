"""Alembic: a database made by the first schema keeps its rows and gains the cohort, forms and facts."""

from __future__ import annotations

import json

from alembic import command
from alembic.config import Config
from sqlalchemy import text

from server.core.db import make_engine
from server.core.migrate import MIGRATIONS, upgrade
from study.dog.protocol import Protocol


def _to(engine, revision: str, step=command.upgrade) -> None:
    config = Config()
    config.set_main_option("script_location", str(MIGRATIONS))
    with engine.begin() as connection:
        config.attributes["connection"] = connection
        step(config, revision)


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
