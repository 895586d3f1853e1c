"""Factories for the API tests: register participants and answer their trials; drive live sessions."""

from __future__ import annotations

import json
import time

import httpx
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect


def bearer(token: str) -> dict[str, str]:
    return {"Authorization": f"Bearer {token}"}


def register(client: httpx.Client, platform: str = "direct", **ids) -> dict:
    response = client.post("/api/participants", json={"platform": platform, **ids})
    assert response.status_code == 201, response.text
    return response.json()


def current_trial(client: httpx.Client, participant: dict) -> dict:
    response = client.get(f"/api/participants/{participant['participant_id']}/trial", headers=bearer(participant["token"]))
    assert response.status_code == 200, response.text
    return response.json()


def answer(client: httpx.Client, participant: dict, trial: dict, value: float, **extra) -> httpx.Response:
    body = {"episode": trial["episode"], "step": trial["step"], "value": value, **extra}
    return client.post(f"/api/participants/{participant['participant_id']}/responses", json=body,
                       headers=bearer(participant["token"]))


QUESTIONNAIRE = {"learning": 5, "change": "got worse", "dog_owner": "no", "strategy": "=praise good moves"}
"""Answers to the default protocol's questionnaire (the formula-like text checks the export's neutralising)."""


def submit_questionnaire(client: httpx.Client, participant: dict, answers: dict | None = None) -> httpx.Response:
    return client.post(f"/api/participants/{participant['participant_id']}/questionnaire",
                       json={"answers": QUESTIONNAIRE if answers is None else answers}, headers=bearer(participant["token"]))


def answer_all(client: httpx.Client, participant: dict, value=lambda trial: 10.0) -> list[tuple[dict, float]]:
    """Answer every remaining trial (and the default questionnaire); returns (trial, value) in order."""
    answered = []
    while (trial := current_trial(client, participant))["phase"] != "done":
        if trial["phase"] == "questionnaire":
            response = submit_questionnaire(client, participant)
            assert response.status_code == 201, response.text
            continue
        v = value(trial)
        response = answer(client, participant, trial, v)
        assert response.status_code == 201, response.text
        answered.append((trial, v))
    return answered


def synthetic_export(folder, *, kind: str = "policy-dependent", participants: int = 90, seed: int = 0,
                     protocol=None):
    """responses.csv, participants.csv and study.json as `coachlab export` writes them (cohort
    "synthetic"), for a crowd simulated offline with the simulator's people and slider noise. `kind` is a trainer of
    study.dog.trainers, or "reward" (feedback = 8 x the task reward of the cell entered) or
    "constant" (nothing but each person's bias). Returns the folder."""
    import json
    from pathlib import Path

    import numpy as np

    from server.core.export import to_csv
    from server.dog.export import PARTICIPANT_COLUMNS, RESPONSE_COLUMNS
    from study.dog.power import intended_along, split
    from study.dog.protocol import Protocol
    from study.dog.trainers import (
        Move,
        draw_person,
        judged_moves,
        model_for,
        respond_many,
    )

    protocol = protocol or Protocol()
    model = model_for("policy-independent" if kind in ("reward", "constant") else kind)
    rng = np.random.default_rng(seed)
    responses, people = [], []
    for condition, n in split(participants, tuple(protocol.conditions)).items():
        trials = protocol.trials(condition)
        label = protocol.conditions[condition].prior_label
        if kind == "reward":
            moves = [Move.from_trial(t.model_dump()) for t in trials]
            intended = 8.0 * judged_moves(moves, [t.phase == "training" for t in trials], protocol.path(label),
                                          protocol.layout.grid, model)[2]
        elif kind == "constant":
            intended = np.zeros(len(trials))
        else:
            intended = intended_along(protocol, condition, model)
        value, touched, ms = respond_many(rng, intended, draw_person(rng, model, size=(n, 1)), model)
        for i in range(n):
            pid = f"{condition[:3]}{i:03d}"
            people.append({"participant_id": pid, "platform": "direct", "condition": condition, "prior_label": label,
                           "status": "completed", "n_responses": len(trials), "cohort": "synthetic",
                           "comprehension_attempts": 0, "study": "dog"}
                          | {c: "" for c in ("worker_hash", "assignment_id", "hit_id", "study_id", "session_id",
                                             "started_at", "completed_at", "completion_code")})
            for j, t in enumerate(trials):
                responses.append({"participant_id": pid, "platform": "direct", "condition": condition,
                                  "prior_label": label, "phase": t.phase, "episode": t.episode, "step": t.step,
                                  "state_x": t.state[0], "state_y": t.state[1], "action": t.action,
                                  "next_x": t.next_state[0], "next_y": t.next_state[1], "value": value[i, j],
                                  "touched": int(touched[i, j]), "shown_at": "", "answered_at": "",
                                  "latency_ms": round(float(ms[i, j]), 1), "trial_index": j, "cohort": "synthetic",
                                  "study": "dog"})
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "responses.csv").write_text(to_csv(responses, RESPONSE_COLUMNS), encoding="utf-8")
    (folder / "participants.csv").write_text(to_csv(people, PARTICIPANT_COLUMNS), encoding="utf-8")
    (folder / "study.json").write_text(json.dumps(protocol.facts(), indent=2, sort_keys=True) + "\n", encoding="utf-8")
    return folder


def synthetic_robot_export(folder, people, *, behavior: str = "follow", seconds: float = 30.0,
                           test_episodes: int = 2):
    """live_sessions.csv, live_events.csv and robot_participants.csv as `coachlab export` writes them
    (cohort "synthetic"), for robot-study participants simulated offline: each of `people` is
    (participant_id, algorithm, seed, trainer) with `trainer` a study.robot.press_judging
    ModelTrainerConfig or a study.robot.trainers TrainerConfig. Each session is made and stored by
    the live store's own functions (server.live.store) in a SQLite file beside the CSVs
    (`live.db`), driven in-process with every hand's move an event (study.live.offline_trainer), and
    scored on `test_episodes` episodes of the test set. Returns the folder."""
    from pathlib import Path

    import numpy as np
    from sqlalchemy import create_engine
    from sqlalchemy.orm import Session

    from server.core.db import Base
    from server.core.export import to_csv
    from server.live import store
    from server.live.export import (
        EVENT_COLUMNS,
        SESSION_COLUMNS,
        event_rows_from,
        session_rows_from,
    )
    from server.robot_study.export import PARTICIPANT_COLUMNS
    from study.live.offline_trainer import drive
    from study.robot.press_judging import ModelTrainer, ModelTrainerConfig
    from study.robot.trainers import Trainer
    from study.robot.turtlebot import DT
    from study.robot_study.evaluation import success_share
    from study.robot_study.measures import summarize

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    engine = create_engine(f"sqlite:///{folder / 'live.db'}")
    Base.metadata.create_all(engine)
    rows = []
    limit = int(round(seconds / DT))
    with Session(engine) as db, db.begin():
        for pid, algorithm, seed, trainer_config in people:
            row, _ = store.new_session(session=db, algorithm=algorithm, seed=seed, label=pid, limit_step=limit)
            live = store.build(row)
            make = ModelTrainer if isinstance(trainer_config, ModelTrainerConfig) else Trainer
            run = drive(live, behavior, seconds, make(trainer_config, live.trainer_rng), np.random.default_rng([seed, 31]))
            store_driven(db, row, live, run)
            presses = [(o.step, float(o.event.value)) for o in run.log if o.event.kind == "feedback"]
            fb = summarize(presses, dt=DT, limit_step=limit)
            score = success_share(live.agent, behavior, test_episodes, seed=2)
            rows.append({c: "" for c in PARTICIPANT_COLUMNS} | {
                "participant_id": pid, "platform": "direct", "cohort": "synthetic", "status": "completed",
                "phase": "done", "algorithm": algorithm, "behavior": behavior, "budget_seconds": seconds,
                "score": score, "test_successes": round(score * test_episodes), "test_episodes": test_episodes,
                "feedback_plus1": fb.plus1, "feedback_plus4": fb.plus4, "feedback_minus1": fb.minus1,
                "feedback_total": fb.total, "feedback_per_minute": fb.per_minute,
                "double_share": "" if fb.double_share is None else fb.double_share,
                "feedback_trend": "" if fb.trend is None else fb.trend,
                "feedback_bins": json.dumps([round(b, 3) for b in fb.bins]), "training_session_id": row.id})
        sessions, events = session_rows_from(db), event_rows_from(db)
    engine.dispose()
    (folder / "live_sessions.csv").write_text(to_csv(sessions, SESSION_COLUMNS), encoding="utf-8")
    (folder / "live_events.csv").write_text(to_csv(events, EVENT_COLUMNS), encoding="utf-8")
    (folder / "robot_participants.csv").write_text(to_csv(rows, PARTICIPANT_COLUMNS), encoding="utf-8")
    return folder



def store_driven(db, row, live, run) -> None:
    """Store a session trained offline (study.live.offline_trainer.drive on store.build(row)) as the live
    store writes a finished one: every event and action in one batch, the lease released."""
    from server.live import store

    owner = store.worker_name()
    store.take_lease(session=db, session_id=row.id, owner=owner, seconds=600)
    counts = live.counts
    store.write(session=db, batch=store.Batch(
        row.id, owner, list(enumerate(run.log, 1)), 1, 0, "".join(map(str, run.actions)),
        {"step": live.step, "t": live.t, "paused": live.paused, "mode": live.mode, "n_plus1": counts[1.0],
         "n_plus4": counts[4.0], "n_minus1": counts[-1.0], "n_events": len(run.log)}, lease_seconds=None))

def offline_session(database_url: str, *, seconds: float, seed: int = 11, algorithm: str = "coach",
                    label: str = "offline", limit_step: int | None = None, stored_seed: int | None = None) -> str:
    """A session of `seconds` simulated seconds driven by the scripted trainer in-process on the follow behaviour,
    every hand's move an event (study.live.offline_trainer), stored in the database by store_driven: what a
    session leaves behind once released (or what another worker stored), made in seconds rather than minutes.
    `stored_seed`: the seed stored with it instead (its log then does not replay)."""
    import numpy as np
    from sqlalchemy import create_engine
    from sqlalchemy.orm import Session

    from server.live import store
    from study.live.offline_trainer import drive
    from study.robot.trainers import Trainer, TrainerConfig

    engine = create_engine(database_url)
    try:
        with Session(engine) as db, db.begin():
            row, _ = store.new_session(session=db, algorithm=algorithm, seed=seed, label=label, limit_step=limit_step)
            live = store.build(row)
            run = drive(live, "follow", seconds, Trainer(TrainerConfig(), live.trainer_rng),
                        np.random.default_rng([seed, 31]))
            store_driven(db, row, live, run)
            if stored_seed is not None:
                row.seed = stored_seed
            return row.id
    finally:
        engine.dispose()


def stored_timeline(database_url: str, session_id: str, seconds: float = 60) -> tuple[tuple, bytes | None]:
    """((step, n_events) of the session, its stored replay timeline's JSON or None: it does not replay) once
    the app has stored one for the session's present step and events."""
    import zlib

    from sqlalchemy import create_engine
    from sqlalchemy.orm import Session

    from server.console.tables import StoredTimeline
    from server.live.tables import LiveSessionRow

    engine = create_engine(database_url)
    deadline = time.monotonic() + seconds
    try:
        while True:
            with Session(engine) as session:
                live, made = session.get(LiveSessionRow, session_id), session.get(StoredTimeline, session_id)
                key = (live.step, live.n_events)
                if made is not None and (made.step, made.n_events) == key:
                    return key, None if made.body is None else zlib.decompress(made.body)
            assert time.monotonic() < deadline, f"no timeline stored for {session_id} at {key}"
            time.sleep(0.1)
    finally:
        engine.dispose()


def settled(client: httpx.Client, session_id: str, admin_token: str) -> dict:
    """The session's admin row once no worker runs it (its last batch is stored when the lease is released)."""
    deadline = time.monotonic() + 20
    while True:
        rows = client.get("/api/admin/live-sessions", headers=bearer(admin_token)).json()
        row = next(r for r in rows if r["session_id"] == session_id)
        if not row["driven"] or time.monotonic() > deadline:
            return row
        time.sleep(0.05)


def live_session(client: httpx.Client, algorithm: str = "coach", **body) -> dict:
    response = client.post("/api/live-sessions", json={"algorithm": algorithm, **body})
    assert response.status_code == 201, response.text
    return response.json()


class LiveSocket:
    """A page's side of /ws/live/{id} over a real WebSocket: send messages, read frames, acks and errors."""

    def __init__(self, base_url: str, session: dict, token: str | None = None):
        token = session["token"] if token is None else token
        query = f"?token={token}" if token else ""
        self.ws = connect(f"{base_url.replace('http://', 'ws://')}/ws/live/{session['session_id']}{query}",
                          open_timeout=20, legacy=True)
        self.frames: list[dict] = []
        self.acks: list[dict] = []
        self.errors: list[str] = []
        self.refused: list[tuple[str, str | None]] = []  # (detail, the refused message's type)

    def __enter__(self) -> "LiveSocket":
        return self

    def __exit__(self, *exc) -> None:
        self.ws.close()

    def send(self, **message) -> None:
        self.ws.send(json.dumps(message))

    def read(self, timeout: float = 10.0) -> dict:
        """The next message (noted in frames / acks / errors)."""
        m = json.loads(self.ws.recv(timeout=timeout))
        {"frame": self.frames, "ack": self.acks, "error": self.errors}[m["type"]].append(
            m["detail"] if m["type"] == "error" else m)
        if m["type"] == "error":
            self.refused.append((m["detail"], m["of"]))
        return m

    def until(self, check, timeout: float = 10.0) -> dict:
        """Read until a message satisfies check(message); that message."""
        deadline = time.monotonic() + timeout
        while not check(m := self.read(max(0.01, deadline - time.monotonic()))):
            assert time.monotonic() < deadline, "the live session never sent what was expected"
        return m

    def frame(self, check=lambda f: True, timeout: float = 10.0) -> dict:
        return self.until(lambda m: m["type"] == "frame" and check(m), timeout)

    def closed_with(self, timeout: float = 20.0) -> tuple[int, str]:
        """(code, reason) the server closed the socket with, within `timeout` seconds in all (a socket
        that keeps sending frames instead fails the test rather than holding it up)."""
        deadline = time.monotonic() + timeout
        try:
            while time.monotonic() < deadline:
                self.read(max(0.01, deadline - time.monotonic()))
        except ConnectionClosed as exc:
            return exc.rcvd.code, exc.rcvd.reason
        raise AssertionError(f"the server had not closed the socket after {timeout:g} s")
