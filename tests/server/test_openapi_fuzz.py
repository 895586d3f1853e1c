"""Schemathesis against /openapi.json: whatever the schema allows (and data it does not),
the server answers as the schema says, never with a 500. Bounded examples per operation.

Driven through Hypothesis directly (`operation.as_strategy()`): schemathesis's own pytest
plugin does not run under this pytest.
"""

from __future__ import annotations

import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings

from server.config import Settings
from tests.conftest import ADMIN_TOKEN, LiveServer

pytestmark = pytest.mark.slow
EXAMPLES = 25


@pytest.fixture(scope="module")
def operations(tmp_path_factory):
    database = tmp_path_factory.mktemp("fuzz") / "fuzz.db"
    with LiveServer(Settings(database_url=f"sqlite:///{database}", admin_token=ADMIN_TOKEN)) as server:
        schema = schemathesis.openapi.from_url(f"{server.url}/openapi.json")
        yield [result.ok() for result in schema.get_all_operations()]


@pytest.mark.parametrize("headers", [{}, {"Authorization": f"Bearer {ADMIN_TOKEN}"}], ids=["anonymous", "admin"])
def test_every_operation_answers_as_documented(operations, headers):
    assert len(operations) >= 7
    for operation in operations:
        @given(case=operation.as_strategy())
        @settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True,
                  database=None)
        def check(case):
            case.call_and_validate(headers=headers)

        check()
