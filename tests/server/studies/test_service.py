"""Studies as rows, on SQLite and PostgreSQL: made, refused, moved through their statuses, copied."""

from __future__ import annotations

import pytest
from sqlalchemy import select

from server.core.db import make_engine, make_session_factory
from server.core.errors import (
    BAD_SLUG,
    BAD_TRANSITION,
    DUPLICATE_SLUG,
    UNKNOWN_EXCLUSION,
    UNKNOWN_STUDY,
    Conflict,
    Invalid,
    NotFound,
)
from server.core.migrate import upgrade
from server.studies import service
from server.studies.tables import Study


@pytest.fixture
def sessions(fresh_database_url):
    engine = make_engine(fresh_database_url)
    upgrade(engine)
    yield make_session_factory(engine)
    engine.dispose()


def slugs(sessions) -> list[str]:
    with sessions() as session:
        return sorted(session.scalars(select(Study.slug)))


def test_a_new_study_is_a_draft_with_its_validated_protocol(sessions):
    with sessions() as session, session.begin():
        study = service.create_study(session=session, slug="pilot-1", kind="dog", title="Pilot",
                                     protocol={"texts": {"title": "A pilot"}}, exclude_studies=["dog"])
    assert (study.status, study.kind, study.title, study.exclude_studies) == ("draft", "dog", "Pilot", ["dog"])
    assert study.protocol == {"texts": {"title": "A pilot"}} and study.facts["conditions"] == ["improving", "steady", "degrading"]
    assert study.opened_at is None and study.created_at is not None
    with sessions() as session:
        served = service.StudyProtocols().served(service.get_study(session=session, slug="pilot-1"))
    assert served.protocol.texts.title == "A pilot" and set(served.trials) == {"improving", "steady", "degrading"}


@pytest.mark.parametrize("kwargs, error, detail", [
    ({"slug": "Has Space"}, Invalid, BAD_SLUG),
    ({"slug": "-starts-with-hyphen"}, Invalid, BAD_SLUG),
    ({"slug": "x" * 65}, Invalid, BAD_SLUG),
    ({"slug": "dog"}, Conflict, DUPLICATE_SLUG),
    ({"exclude_studies": ["nowhere"]}, Conflict, UNKNOWN_EXCLUSION),
    ({"protocol": {"conditions": {}}}, Conflict, "protocol: a protocol needs at least one condition"),
    ({"protocol": {"layout": {"start": [9, 9]}}}, Conflict, None),
    ({"kind": "robot", "protocol": {"budget_seconds": 1}}, Conflict,
     "protocol.budget_seconds: Input should be greater than or equal to 5"),
])
def test_bad_input_is_refused_with_a_sentence_and_stores_nothing(sessions, kwargs, error, detail):
    before = slugs(sessions)
    with pytest.raises(error) as refused, sessions() as session, session.begin():
        service.create_study(session=session, **({"slug": "fine", "kind": "dog"} | kwargs))
    if detail is not None:
        assert refused.value.detail == detail
    else:
        assert refused.value.detail.startswith("protocol.layout")
    assert slugs(sessions) == before


def test_status_moves_only_as_allowed_and_a_refusal_changes_nothing(sessions):
    with sessions() as session, session.begin():
        service.create_study(session=session, slug="s", kind="robot")
    for status in ("open", "paused", "open", "closed"):
        with sessions() as session, session.begin():
            study = service.change_study(session=session, slug="s", status=status)
        assert study.status == status
    assert study.opened_at is not None and study.closed_at is not None
    for status in ("open", "paused", "draft"):
        with pytest.raises(Conflict) as refused, sessions() as session, session.begin():
            service.change_study(session=session, slug="s", status=status, title="changed")
        assert refused.value.detail == BAD_TRANSITION
    with sessions() as session:
        assert (service.get_study(session=session, slug="s").status,
                service.get_study(session=session, slug="s").title) == ("closed", "s")
    with pytest.raises(Conflict), sessions() as session, session.begin():  # a draft cannot be paused
        service.create_study(session=session, slug="d", kind="dog")
        service.change_study(session=session, slug="d", status="paused")
    assert "d" not in slugs(sessions)


def test_unknown_slug_is_not_found_and_copy_makes_a_draft_with_the_same_protocol(sessions):
    with pytest.raises(NotFound) as missing, sessions() as session:
        service.get_study(session=session, slug="nowhere")
    assert missing.value.detail == UNKNOWN_STUDY
    with sessions() as session, session.begin():
        service.create_study(session=session, slug="a", kind="dog", protocol={"tutorial": ["up", "down"]},
                             exclude_studies=["robot"])
        service.change_study(session=session, slug="a", status="open")
    with sessions() as session, session.begin():
        copy = service.copy_study(session=session, slug="a", new_slug="b")
    assert (copy.kind, copy.status, copy.protocol, copy.exclude_studies) == ("dog", "draft", {"tutorial": ["up", "down"]},
                                                                            ["robot"])


def test_the_default_studies_are_open_and_exclude_each_other(sessions):
    with sessions() as session, session.begin():
        service.ensure_default_studies(session=session, protocols={"dog": None, "robot": {"budget_seconds": 60}})
    with sessions() as session:
        dog, robot = (service.get_study(session=session, slug=s) for s in ("dog", "robot"))
        assert (dog.status, dog.exclude_studies, robot.exclude_studies) == ("open", ["robot"], ["dog"])
        assert robot.facts["budget_seconds"] == 60 and dog.facts["final_episode"] == 3
