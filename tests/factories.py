"""Factories for the API tests: register participants and answer their trials."""

from __future__ import annotations

import httpx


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
