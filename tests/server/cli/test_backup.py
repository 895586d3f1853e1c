"""`coachlab backup` under load, restoring it, and a deleted database never coming back empty."""

from __future__ import annotations

import signal
import sqlite3
import subprocess
import threading
import time

import httpx
import pytest

from server.cli import main
from server.core.config import Settings
from tests.conftest import ADMIN_TOKEN, LiveServer, free_port
from tests.factories import bearer, current_trial, register
from tests.server.test_serve_crash import COACHLAB, CRASH_ADMIN, start_server


def answer_until(url: str, stop: threading.Event, acked: list[tuple[float, str, int, int]]) -> None:
    """Participants answering one after another until `stop`; each acknowledged answer with its time."""
    with httpx.Client(base_url=url, timeout=30) as client:
        while not stop.is_set():
            me = register(client)
            trial = current_trial(client, me)
            while trial["phase"] not in ("done", "questionnaire") and not stop.is_set():
                reply = client.post(f"/api/participants/{me['participant_id']}/responses", headers=bearer(me["token"]),
                                    json={"episode": trial["episode"], "step": trial["step"], "value": 5.0})
                assert reply.status_code == 201, reply.text
                acked.append((time.monotonic(), me["participant_id"], trial["episode"], trial["step"]))
                trial = reply.json()["next"]


@pytest.mark.slow
def test_a_backup_taken_under_load_holds_every_acknowledged_answer_and_restores(tmp_path):
    db, port = tmp_path / "study.db", free_port()
    proc = start_server(f"sqlite:///{db}", port, tmp_path / "serve.log")
    stop, acked = threading.Event(), []
    writers = [threading.Thread(target=answer_until, args=(f"http://127.0.0.1:{port}", stop, acked)) for _ in range(4)]
    try:
        for w in writers:
            w.start()
        deadline = time.monotonic() + 120
        while len(acked) < 150:
            assert all(w.is_alive() for w in writers) and time.monotonic() < deadline, len(acked)
            time.sleep(0.05)
        started = time.monotonic()
        run = subprocess.run([COACHLAB, "backup", "--database-url", f"sqlite:///{db}", "--out", str(tmp_path / "copy.db")],
                             capture_output=True, text=True, timeout=60)
        time.sleep(0.3)  # answers keep landing after the backup
    finally:
        stop.set()
        for w in writers:
            w.join()
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith(f"wrote {tmp_path / 'copy.db'} (") and " responses)" in run.stdout
    before = {(pid, e, s) for t, pid, e, s in acked if t < started}
    with sqlite3.connect(tmp_path / "copy.db") as copy:
        stored = set(copy.execute("SELECT participant_id, episode, step FROM responses"))
    assert before <= stored and len(stored) < len(acked)  # all acknowledged before it; not those after

    restored = tmp_path / "restored.db"
    restored.write_bytes((tmp_path / "copy.db").read_bytes())
    port = free_port()
    proc = start_server(f"sqlite:///{restored}", port, tmp_path / "restored.log")
    try:
        rows = httpx.get(f"http://127.0.0.1:{port}/api/admin/export/responses.csv",
                         headers=bearer(CRASH_ADMIN)).text.splitlines()
        assert len(rows) - 1 == len(stored)
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)


def test_backup_refuses_what_it_cannot_do(tmp_path, capsys):
    (tmp_path / "exists.db").write_text("")
    sqlite3.connect(tmp_path / "study.db").close()
    cases = [
        (["--database-url", "postgresql://postgres@127.0.0.1:5432/study", "--out", "x.dump"],
         "back up PostgreSQL with pg_dump: pg_dump --format=custom --file=x.dump postgresql://postgres@127.0.0.1:5432/study"),
        (["--database-url", f"sqlite:///{tmp_path / 'nope.db'}", "--out", str(tmp_path / "o.db")], f"no database at {tmp_path / 'nope.db'}"),
        (["--database-url", f"sqlite:///{tmp_path / 'study.db'}", "--out", str(tmp_path / "exists.db")], "already exists"),
    ]
    for argv, reason in cases:
        assert main(["backup", *argv]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and reason in err, err
    assert not (tmp_path / "o.db").exists() and (tmp_path / "exists.db").read_text() == ""


@pytest.mark.slow
def test_serve_will_not_recreate_a_deleted_database_unless_told(tmp_path):
    db, port = tmp_path / "study.db", free_port()
    proc = start_server(f"sqlite:///{db}", port, tmp_path / "serve.log")
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=30)
    assert (tmp_path / "study.db.created").exists()
    for leftover in (db, tmp_path / "study.db-wal", tmp_path / "study.db-shm"):
        leftover.unlink(missing_ok=True)
    refused = subprocess.run([COACHLAB, "serve", "--port", str(port), "--database-url", f"sqlite:///{db}"],
                             capture_output=True, text=True, timeout=60)
    assert refused.returncode == 2 and refused.stderr.count("\n") == 1
    assert f"no database at {db}, but study.db.created says one was made there" in refused.stderr
    assert "--init" in refused.stderr and not db.exists()
    proc = start_server(f"sqlite:///{db}", port, tmp_path / "serve.log", extra=["--init"])
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=30)
    assert db.exists()


def test_healthz_and_writes_notice_a_deleted_or_read_only_database(tmp_path):
    db = tmp_path / "study.db"
    with LiveServer(Settings(database_url=f"sqlite:///{db}", admin_token=ADMIN_TOKEN)) as server, \
            httpx.Client(base_url=server.url, timeout=30) as client:
        me = register(client)
        trial = current_trial(client, me)
        assert client.get("/healthz").json() == {"status": "ok", "database": "sqlite"}
        subprocess.run(["chattr", "+i", str(db)], check=True)
        try:
            sick = client.get("/healthz")
        finally:
            subprocess.run(["chattr", "-i", str(db)], check=True)
        assert (sick.status_code, sick.json()) == (503, {"detail": "the database file is not writable"})
        assert client.get("/healthz").status_code == 200
        db.rename(tmp_path / "moved.db")
        gone = client.get("/healthz")
        assert gone.status_code == 503 and gone.headers["retry-after"] == "2"
        assert gone.json()["detail"].startswith("the database file was deleted or replaced while serving")
        reply = client.post(f"/api/participants/{me['participant_id']}/responses", headers=bearer(me["token"]),
                            json={"episode": trial["episode"], "step": trial["step"], "value": 1.0})
        assert reply.status_code == 503  # not acknowledged into a file nobody will find
