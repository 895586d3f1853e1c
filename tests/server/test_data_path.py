"""What a participant or a stranger can send, and what the server stores and exports of it."""

from __future__ import annotations

import pytest

from tests.factories import bearer, current_trial, register


def summary_started(api, admin) -> int:
    return sum(c["started"] for c in api.get("/api/admin/summary", headers=admin).json()["conditions"].values())


@pytest.mark.parametrize("field, value", [
    ("episode", 2**63), ("episode", 2**31), ("step", 2**31), ("episode", True), ("step", -1), ("client_ms", 1e300),
])
def test_numbers_outside_a_column_are_422_and_store_nothing(api, admin, field, value):
    me = register(api)
    trial = current_trial(api, me)
    body = {"episode": trial["episode"], "step": trial["step"], "value": 1.0, field: value}
    reply = api.post(f"/api/participants/{me['participant_id']}/responses", json=body, headers=bearer(me["token"]))
    assert reply.status_code == 422 and reply.json()["detail"][0]["loc"] == ["body", field]
    assert current_trial(api, me)["index"] == 0
    assert api.get("/healthz").status_code == 200  # the connection and the server are fine
