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


def answer_all(client: httpx.Client, participant: dict, value=lambda trial: 10.0) -> list[tuple[dict, float]]:
    """Answer every remaining trial; returns (trial, value) in order."""
    answered = []
    while (trial := current_trial(client, participant))["phase"] != "done":
        v = value(trial)
        response = answer(client, participant, trial, v)
        assert response.status_code == 201, response.text
        answered.append((trial, v))
    return answered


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
        """(code, reason) the server closed the socket with."""
        try:
            while True:
                self.read(timeout)
        except ConnectionClosed as exc:
            return exc.rcvd.code, exc.rcvd.reason
