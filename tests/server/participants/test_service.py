"""A participant as every caller gets it (server.participants.service.ParticipantRecord), on a real SQLite file."""

from __future__ import annotations

import dataclasses
import random
import secrets

import pytest

from server.core.db import make_engine, make_session_factory
from server.core.deps import participant_of
from server.core.migrate import upgrade
from server.participants import service
from server.participants.schemas import Registration
from server.participants.tables import Participant


@pytest.fixture
def sessions(tmp_path):
    engine = make_engine(f"sqlite:///{tmp_path / 'study.db'}")
    upgrade(engine)
    yield make_session_factory(engine)
    engine.dispose()


def register(session, token: str, worker: str = "w1"):
    return service.register(session=session, body=Registration(platform="prolific", worker_id=worker, session_id="s1"),
                            token=token, conditions={"a": "A", "b": "B"}, active_minutes=60, rng=random.Random(0))


def test_a_record_holds_every_column_of_the_table():
    assert [f.name for f in dataclasses.fields(service.ParticipantRecord)] == list(Participant.__table__.c.keys())


def test_registering_and_finding_give_the_same_frozen_record(sessions):
    token = secrets.token_urlsafe(32)
    with sessions() as s, s.begin():
        made, _, created = register(s, token)
        again, _, created_again = register(s, token)  # a retry batched into the same transaction, not flushed yet
    assert (created, created_again) == (True, False)
    with sessions() as s, s.begin():
        found = participant_of(s, made.id, token)
    assert type(made) is type(again) is type(found) is service.ParticipantRecord
    assert made == again == dataclasses.replace(found, started_at=made.started_at)  # SQLite drops the time zone
    with pytest.raises(dataclasses.FrozenInstanceError):
        found.status = "completed"


def test_complete_writes_the_row(sessions):
    token = secrets.token_urlsafe(32)
    with sessions() as s, s.begin():
        made, _, _ = register(s, token)
    with sessions() as s, s.begin():
        service.complete(session=s, participant_id=made.id, at=made.started_at)
    with sessions() as s, s.begin():
        done = participant_of(s, made.id, token)
    assert done.status == "completed" and done.completed_at is not None


def test_a_worker_registering_twice_in_one_batch_is_refused_the_second_time(sessions):
    with sessions() as s, s.begin():
        register(s, secrets.token_urlsafe(32))
        with pytest.raises(service.Conflict) as refused:  # a new token, same worker, same transaction, nothing flushed
            register(s, secrets.token_urlsafe(32))
    assert refused.value.detail == service.ALREADY_PARTICIPATED
    with sessions() as s:
        assert s.query(Participant).count() == 1


def test_a_rolled_back_registration_is_not_found_by_the_next_transaction(sessions):
    token = secrets.token_urlsafe(32)
    with sessions() as s:
        with s.begin():
            register(s, token)
            s.rollback()
        with s.begin():  # the same session, a new transaction: the forgotten row must register afresh
            _, _, created = register(s, token)
    assert created


def test_a_batch_of_registrations_is_written_by_one_insert(sessions):
    from sqlalchemy import event

    inserts = []
    with sessions() as s, s.begin():
        event.listen(s.get_bind(), "before_cursor_execute",
                     lambda conn, cursor, statement, *rest: inserts.append(statement)
                     if statement.startswith("INSERT INTO participants") else None)
        for i in range(20):
            register(s, secrets.token_urlsafe(32), worker=f"w{i}")
    assert len(inserts) == 1
    with sessions() as s:
        assert s.query(Participant).count() == 20
