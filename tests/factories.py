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


def answer_all(client: httpx.Client, participant: dict, value=lambda trial: 10.0) -> list[tuple[dict, float]]:
    """Answer every remaining trial; returns (trial, value) in order."""
    answered = []
    while (trial := current_trial(client, participant))["phase"] != "done":
        v = value(trial)
        response = answer(client, participant, trial, v)
        assert response.status_code == 201, response.text
        answered.append((trial, v))
    return answered


def synthetic_export(folder, *, kind: str = "policy-dependent", participants: int = 90, seed: int = 0,
                     protocol=None):
    """responses.csv and participants.csv as `coachlab export` writes them, for a crowd simulated
    offline with the simulator's people and slider noise. `kind` is a trainer of
    study.trainers.dog, or "reward" (feedback = 8 x the task reward of the cell entered) or
    "constant" (nothing but each person's bias). Returns the folder."""
    from pathlib import Path

    import numpy as np

    from server.export import PARTICIPANT_COLUMNS, RESPONSE_COLUMNS, to_csv
    from study.experiments.dog.power import intended_along, split
    from study.protocol import Protocol
    from study.trainers.dog import Move, draw_person, judged_moves, model_for, respond_many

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
                           "status": "completed", "n_responses": len(trials)}
                          | {c: "" for c in ("worker_hash", "assignment_id", "hit_id", "study_id", "session_id",
                                             "started_at", "completed_at", "completion_code")})
            for j, t in enumerate(trials):
                responses.append({"participant_id": pid, "platform": "direct", "condition": condition,
                                  "prior_label": label, "phase": t.phase, "episode": t.episode, "step": t.step,
                                  "state_x": t.state[0], "state_y": t.state[1], "action": t.action,
                                  "next_x": t.next_state[0], "next_y": t.next_state[1], "value": value[i, j],
                                  "touched": int(touched[i, j]), "shown_at": "", "answered_at": "",
                                  "latency_ms": round(float(ms[i, j]), 1), "trial_index": j})
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "responses.csv").write_text(to_csv(responses, RESPONSE_COLUMNS), encoding="utf-8")
    (folder / "participants.csv").write_text(to_csv(people, PARTICIPANT_COLUMNS), encoding="utf-8")
    return folder
