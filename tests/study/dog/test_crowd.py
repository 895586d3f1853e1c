"""`coachlab crowd` against a real uvicorn serving the real app on a temporary SQLite file.

The crowd's answers must be exactly what the feedback model gives (same per-participant
Generator), land in the export, and `coachlab report --database-url` must read them as the
CSV export does.
"""

from __future__ import annotations

import csv
import io
import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx
import numpy as np
import pytest

from server.cli import main
from server.core.config import Settings
from study.dog.crowd import run_crowd
from study.dog.protocol import Protocol
from study.dog.trainers import model_for, simulate_participant
from tests.conftest import LiveServer, free_port

ADMIN = "crowd-test-admin-token-0123456789abcdef"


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
    assert {r["cohort"] for r in rows} == {"synthetic"}  # a simulation never passes for live data
    assert main(["report", "--database-url", database_url, "--format", "json"]) == 2
    assert "no completed live participant in condition 'improving'" in capsys.readouterr().err
    assert main(["report", "--database-url", database_url, "--format", "json", "--cohort", "synthetic"]) == 0
    from_db = json.loads(capsys.readouterr().out)
    assert main(["report", "--csv", str(csv_path), "--format", "json", "--cohort", "synthetic"]) == 0
    from_csv = json.loads(capsys.readouterr().out)
    assert from_db["conditions"] == from_csv["conditions"]
    assert from_db["participants"] == {"status": "completed", "excluded": 0, "n": 6, "cohort": "synthetic", "left_out": {}}

    # the feedback models read every answer, from the database as from the CSV
    assert main(["report", "--database-url", database_url, "--models", "--format", "json", "--cohort", "synthetic"]) == 0
    models_db = json.loads(capsys.readouterr().out)["models"]
    assert main(["report", "--csv", str(csv_path), "--models", "--format", "json", "--cohort", "synthetic"]) == 0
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


README_EXAMPLE = {  # the README's "Your own protocol" example (docs/dog-study.md), verbatim
    "layout": {"width": 4, "height": 2, "start": [0, 0], "goal": [3, 0], "green": [[1, 0], [2, 0]]},
    "behaviours": {"bad": ["right", "right", "right"], "good": ["up", "right", "right", "right", "down"],
                   "alright": ["up", "right", "right", "right", "down"]},
    "tutorial": ["up"],
    "conditions": {"improving": {"prior_label": "bad", "episodes": ["bad", "alright"]},
                   "steady": {"prior_label": "alright", "episodes": ["alright", "alright"]}}}


def _serve(coachlab: str, port: int, db: str, protocol: list[str]) -> subprocess.Popen:
    serve = subprocess.Popen([coachlab, "serve", "--port", str(port), "--database-url", db, *protocol],
                             env={**os.environ, "COACHLAB_ADMIN_TOKEN": ADMIN}, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    for _ in range(200):
        try:
            if httpx.get(f"http://127.0.0.1:{port}/healthz").status_code == 200:
                return serve
        except httpx.TransportError:
            time.sleep(0.1)
    serve.kill()
    raise RuntimeError("coachlab serve did not start")


@pytest.mark.slow
@pytest.mark.parametrize("protocol", [None, README_EXAMPLE], ids=["seed", "readme-example"])
def test_serve_crowd_export_report_chain(tmp_path, protocol):
    """The researcher's commands, each its own process: serve, crowd, export, report."""
    coachlab = str(Path(sys.executable).with_name("coachlab"))
    flags = []
    if protocol is not None:
        (tmp_path / "protocol.json").write_text(json.dumps(protocol))
        flags = ["--protocol", str(tmp_path / "protocol.json")]
    db = f"sqlite:///{tmp_path / 'study.db'}"
    conditions = list((protocol or {}).get("conditions", Protocol().conditions))
    per = 3
    port = free_port()
    serve = _serve(coachlab, port, db, flags)
    try:
        crowd = subprocess.run([coachlab, "crowd", "--url", f"http://127.0.0.1:{port}", "--participants",
                                str(per * len(conditions)), "--concurrency", "3", "--no-progress"], capture_output=True, text=True)
        assert crowd.returncode == 0, crowd.stderr
    finally:
        serve.terminate()
        serve.wait(timeout=10)
    assert crowd.stdout.startswith(f"completed {per * len(conditions)}/{per * len(conditions)} participants")
    export = subprocess.run([coachlab, "export", "--database-url", db, "--out", str(tmp_path / "export")],
                            capture_output=True, text=True)
    assert export.returncode == 0, export.stderr
    facts = json.loads((tmp_path / "export" / "study.json").read_text())
    assert facts["conditions"] == conditions and facts["final_episode"] == (2 if protocol else 3)
    out = tmp_path / "report"
    report = subprocess.run([coachlab, "report", "--csv", str(tmp_path / "export" / "responses.csv"),
                             "--participants", str(tmp_path / "export" / "participants.csv"), "--cohort", "synthetic",
                             "--out", str(out)], capture_output=True, text=True)
    assert report.returncode == 0, report.stderr
    n = per * len(conditions)
    assert f"# Feedback on training episode {facts['final_episode']}, step 0" in report.stdout
    assert f"N = {n}: completed synthetic participants only (0 others excluded; left out: no other cohort)." in report.stdout
    assert f"| {conditions[0]} | {per} |" in report.stdout and "## Findings" in report.stdout
    assert f"across the {'two' if protocol else 'three'} conditions" in report.stdout
    assert (out / "feedback_first_step.png").read_bytes().startswith(b"\x89PNG")
    live = subprocess.run([coachlab, "report", "--database-url", db], capture_output=True, text=True)
    assert live.returncode == 2 and "no completed live participant" in live.stderr  # the default: live data only


def test_command_offers_every_feedback_model():
    from server.cli import crowd as crowd_command
    from study.dog.trainers import TRAINERS
    from study.robot.press_judging import MODELS

    assert crowd_command.DOG_TRAINERS == TRAINERS and crowd_command.ROBOT_TRAINERS == ("scripted", *MODELS)
    assert crowd_command.TRAINERS_BY_KIND == {"dog": TRAINERS, "robot": ("scripted", *MODELS)}
