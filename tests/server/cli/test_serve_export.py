"""`coachlab serve` and `coachlab export` as a researcher runs them."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import httpx
import pytest

from server.cli import main
from server.core.config import Settings
from tests.conftest import ADMIN_TOKEN, LiveServer, free_port
from tests.factories import answer_all, register

COACHLAB = str(Path(sys.executable).with_name("coachlab"))


@pytest.mark.slow
def test_export_writes_both_files(tmp_path, capsys):
    url = f"sqlite:///{tmp_path / 'study.db'}"
    with LiveServer(Settings(database_url=url, admin_token=ADMIN_TOKEN)) as server, httpx.Client(base_url=server.url, timeout=30) as client:
        me = register(client, "mturk", worker_id="W77")
        answered = answer_all(client, me, value=lambda t: -7.5)
    assert main(["export", "--database-url", url, "--out", str(tmp_path / "out")]) == 0
    assert f"({len(answered)} responses)" in capsys.readouterr().out
    responses = list(csv.DictReader((tmp_path / "out" / "responses.csv").open()))
    participants = list(csv.DictReader((tmp_path / "out" / "participants.csv").open()))
    assert len(responses) == len(answered) and {r["value"] for r in responses} == {"-7.5"}
    assert participants[0]["status"] == "completed" and "W77" not in (tmp_path / "out" / "participants.csv").read_text()
    assert responses[0].keys() >= {"participant_id", "platform", "condition", "prior_label", "phase", "episode", "step",
                                   "state_x", "state_y", "action", "next_x", "next_y", "value", "touched", "shown_at",
                                   "answered_at", "latency_ms"}


@pytest.mark.slow
def test_export_of_a_missing_database_is_exit_2(tmp_path):
    run = subprocess.run([COACHLAB, "export", "--database-url", f"sqlite:///{tmp_path / 'nope.db'}"], capture_output=True, text=True)
    assert run.returncode == 2
    assert run.stderr.strip() == f"coachlab: error: no database at {tmp_path / 'nope.db'}"
    assert not (tmp_path / "nope.db").exists()


@pytest.mark.slow
def test_serve_refuses_a_bad_protocol_in_one_line(tmp_path):
    (tmp_path / "p.json").write_text('{"tutorial": ["down"]}')
    run = subprocess.run([COACHLAB, "serve", "--protocol", str(tmp_path / "p.json"),
                          "--database-url", f"sqlite:///{tmp_path / 's.db'}"], capture_output=True, text=True, timeout=60)
    assert run.returncode == 2
    assert run.stderr.count("\n") == 1 and "the tutorial leaves the grid" in run.stderr
    assert not (tmp_path / "s.db").exists()


@pytest.mark.parametrize("argv, reason", [
    (["--port", "99999"], "--port must be 1-65535, not 99999"),
    (["--database-url", "foo://x"], "coachlab: error: cannot open database foo://x: "),
    (["--database-url", "not-a-url"], "coachlab: error: cannot open database not-a-url: "),
])
def test_serve_refuses_bad_flags_in_one_line(argv, reason, capsys):
    port = [] if "--port" in argv else ["--port", str(free_port())]
    assert main(["serve", *port, *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and reason in err


@pytest.mark.slow
def test_serve_makes_and_keeps_an_admin_token(tmp_path):
    from server.core.admin_token import resolve_admin_token

    settings = Settings(database_url=f"sqlite:///{tmp_path / 'study.db'}", admin_token=None)
    token, path = resolve_admin_token(settings)
    assert path == tmp_path / "study.db.admin-token" and len(token) >= 24
    assert oct(path.stat().st_mode & 0o777) == "0o600"
    assert resolve_admin_token(settings) == (token, path)


@pytest.mark.slow
def test_serve_on_a_port_in_use_changes_nothing_and_exits_2(tmp_path):
    import socket

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        run = subprocess.run([COACHLAB, "serve", "--port", str(port), "--database-url", f"sqlite:///{tmp_path / 's.db'}"],
                             capture_output=True, text=True, timeout=60, env={**os.environ, "COACHLAB_ADMIN_TOKEN": ""})
    assert run.returncode == 2 and run.stdout == ""  # no banner
    assert run.stderr == f"coachlab: error: port {port} on 127.0.0.1 is in use (another coachlab serve?): choose another with --port\n"
    assert list(tmp_path.iterdir()) == []  # no database, no admin-token file


def test_a_bad_cohort_variable_is_refused_in_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("COACHLAB_COHORT", "synthetic")  # only a link or the crowd marks participants synthetic
    assert main(["serve", "--port", str(free_port()), "--database-url", f"sqlite:///{tmp_path / 's.db'}"]) == 2
    assert capsys.readouterr().err == "coachlab: error: COACHLAB_COHORT: Input should be 'live' or 'pilot'\n"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_serve_refuses_another_protocol_once_participants_joined(tmp_path):
    """The stored facts say how the answers are analysed: a second protocol on the same
    database would make the export describe the first study's answers wrongly."""
    import json

    from tests.study.dog.test_crowd import README_EXAMPLE

    url = f"sqlite:///{tmp_path / 'study.db'}"
    with LiveServer(Settings(database_url=url, admin_token=ADMIN_TOKEN)) as server, httpx.Client(base_url=server.url) as client:
        register(client)
    (tmp_path / "other.json").write_text(json.dumps(README_EXAMPLE))
    assert main(["export", "--database-url", url, "--out", str(tmp_path / "before")]) == 0
    run = subprocess.run([COACHLAB, "serve", "--port", str(free_port()), "--protocol", str(tmp_path / "other.json"),
                          "--database-url", url], capture_output=True, text=True, timeout=60,
                         env={**os.environ, "COACHLAB_ADMIN_TOKEN": ADMIN_TOKEN})
    assert run.returncode == 2 and run.stdout == ""
    assert run.stderr.count("\n") == 1 and "holds 1 participant(s) of a dog study whose protocol differs in" in run.stderr
    assert "conditions" in run.stderr
    assert main(["export", "--database-url", url, "--out", str(tmp_path / "after")]) == 0
    assert (tmp_path / "after" / "study.json").read_text() == (tmp_path / "before" / "study.json").read_text()


def test_a_protocol_may_change_before_anyone_joins(tmp_path):
    import json

    from server.core.db import make_engine, make_session_factory
    from server.core.migrate import upgrade
    from server.dog.export import facts_conflict, save_study_facts, study_facts_from
    from study.dog.protocol import Protocol
    from tests.study.dog.test_crowd import README_EXAMPLE

    engine = make_engine(f"sqlite:///{tmp_path / 'study.db'}")
    try:
        upgrade(engine)
        factory = make_session_factory(engine)
        save_study_facts(factory, Protocol().facts())
        other = Protocol.model_validate(README_EXAMPLE).facts()
        with factory() as session:
            assert facts_conflict(session, other) is None and facts_conflict(session, Protocol().facts()) is None
        save_study_facts(factory, other)
        with factory() as session:
            assert study_facts_from(session) == json.loads(json.dumps(other))
    finally:
        engine.dispose()
