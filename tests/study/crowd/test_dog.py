"""`coachlab crowd` against a real uvicorn serving the real app on a temporary SQLite file.

The crowd's answers must be exactly what the feedback model gives (same per-participant
Generator), land in the export, and `coachlab report --database-url` must read them as the
CSV export does.
"""

from __future__ import annotations

import csv
import io
import json
import socket
import time

import httpx
import numpy as np
import pytest

from server.cli import main
from server.config import Settings
from study.crowd.dog import run_crowd
from study.protocol import Protocol
from study.trainers.dog import model_for, simulate_participant
from tests.conftest import LiveServer

ADMIN = "secret"


@pytest.fixture
def server(tmp_path):
    """Base URL and database URL of a live server on a fresh SQLite file; stopped after the test."""
    database_url = f"sqlite:///{tmp_path / 'crowd.db'}"
    with LiveServer(Settings(database_url=database_url, admin_token=ADMIN)) as live:
        yield live.url, database_url


def _export(url: str) -> list[dict]:
    reply = httpx.get(f"{url}/api/admin/export/responses.csv", headers={"Authorization": f"Bearer {ADMIN}"})
    assert reply.status_code == 200
    return list(csv.DictReader(io.StringIO(reply.text)))


@pytest.mark.slow
def test_crowd_answers_as_the_model_and_report_reads_the_database(server, tmp_path, capsys):
    url, database_url = server
    result = run_crowd(url, 6, trainer="policy-dependent", concurrency=1, seed=11)
    assert (result.completed, result.errors) == (6, ())
    assert result.by_condition == {"improving": 2, "steady": 2, "degrading": 2}

    rows = _export(url)
    protocol = Protocol()
    assert result.responses == len(rows) == sum(2 * len(protocol.trials(c)) for c in protocol.conditions)
    # concurrency 1: participant i registered i-th and drew from the i-th spawned Generator
    by_participant: dict[str, list[dict]] = {}
    for row in rows:
        by_participant.setdefault(row["participant_id"], []).append(row)
    order = sorted(by_participant, key=lambda pid: min(r["shown_at"] for r in by_participant[pid]))
    rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(11).spawn(6)]
    model = model_for("policy-dependent")
    for pid, rng in zip(order, rngs):
        mine = sorted(by_participant[pid], key=lambda r: int(r["trial_index"]))
        condition = mine[0]["condition"]
        trials = [t.model_dump() for t in protocol.trials(condition)]
        prior = protocol.path(protocol.conditions[condition].prior_label)
        expected = simulate_participant(rng, trials, prior, protocol.layout.grid, model)
        assert [float(r["value"]) for r in mine] == [a.value for a in expected]
        assert [r["touched"] == "1" for r in mine] == [a.touched for a in expected]
        assert [r["phase"] for r in mine][:3] == ["tutorial"] * 3

    csv_path = tmp_path / "responses.csv"
    csv_path.write_text(httpx.get(f"{url}/api/admin/export/responses.csv",
                                  headers={"Authorization": f"Bearer {ADMIN}"}).text)
    assert main(["report", "--database-url", database_url, "--format", "json"]) == 0
    from_db = json.loads(capsys.readouterr().out)
    assert main(["report", "--csv", str(csv_path), "--format", "json"]) == 0
    from_csv = json.loads(capsys.readouterr().out)
    assert from_db["conditions"] == from_csv["conditions"]
    assert from_db["participants"] == {"status": "completed", "excluded": 0, "n": 6}

    # the feedback models read every answer, from the database as from the CSV
    assert main(["report", "--database-url", database_url, "--models", "--format", "json"]) == 0
    models_db = json.loads(capsys.readouterr().out)["models"]
    assert main(["report", "--csv", str(csv_path), "--models", "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out)["models"] == models_db
    assert sorted(p["participant_id"] for p in models_db["per_participant"]) == sorted(by_participant)
    assert [p["answers"] for p in models_db["per_participant"]] == [len(by_participant[p["participant_id"]])
                                                                   for p in models_db["per_participant"]]


@pytest.mark.slow
def test_crowd_command_prints_counts_and_rate(server, capsys):
    url, _ = server
    assert main(["crowd", "--url", url, "--participants", "3", "--trainer", "policy-independent",
                 "--concurrency", "3", "--no-progress"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "completed 3/3 participants (improving 1, steady 1, degrading 1) [policy-independent]"
    protocol = Protocol()
    responses = sum(len(protocol.trials(c)) for c in protocol.conditions)  # one participant per condition
    assert out[1].startswith(f"{responses} responses in ") and "responses/s at concurrency 3" in out[1]


def test_crowd_on_a_dead_url_exits_2(capsys):
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    port = sock.getsockname()[1]
    sock.close()  # nothing listens here now
    assert main(["crowd", "--url", f"http://127.0.0.1:{port}", "--participants", "1", "--no-progress"]) == 2
    assert capsys.readouterr().err.startswith(f"coachlab: error: cannot reach http://127.0.0.1:{port}")


@pytest.mark.slow
def test_serve_crowd_export_report_chain(tmp_path):
    """The researcher's commands, each its own process: serve, crowd, export, report."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    coachlab = str(Path(sys.executable).with_name("coachlab"))
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    port = sock.getsockname()[1]
    sock.close()
    db = f"sqlite:///{tmp_path / 'study.db'}"
    env = {**os.environ, "COACHLAB_ADMIN_TOKEN": ADMIN}
    serve = subprocess.Popen([coachlab, "serve", "--port", str(port), "--database-url", db], env=env,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        url = f"http://127.0.0.1:{port}"
        for _ in range(100):
            try:
                if httpx.get(f"{url}/healthz").status_code == 200:
                    break
            except httpx.TransportError:
                time.sleep(0.1)
        crowd = subprocess.run([coachlab, "crowd", "--url", url, "--participants", "9", "--concurrency", "3"],
                               capture_output=True, text=True, env=env)
        assert crowd.returncode == 0, crowd.stderr
        assert crowd.stdout.startswith("completed 9/9 participants (improving 3, steady 3, degrading 3)")
    finally:
        serve.terminate()
        serve.wait(timeout=10)
    export = subprocess.run([coachlab, "export", "--database-url", db, "--out", str(tmp_path / "export")],
                            capture_output=True, text=True)
    assert export.returncode == 0, export.stderr
    out = tmp_path / "report"
    report = subprocess.run([coachlab, "report", "--csv", str(tmp_path / "export" / "responses.csv"),
                             "--participants", str(tmp_path / "export" / "participants.csv"), "--out", str(out)],
                            capture_output=True, text=True)
    assert report.returncode == 0, report.stderr
    assert "N = 9: completed participants only" in report.stdout
    assert "| improving | 3 |" in report.stdout and "## Findings" in report.stdout
    assert (out / "feedback_first_step.png").read_bytes().startswith(b"\x89PNG")


def test_command_offers_every_feedback_model():
    from server.cli import crowd as crowd_command
    from study.trainers.dog import TRAINERS

    assert crowd_command.TRAINERS == TRAINERS
