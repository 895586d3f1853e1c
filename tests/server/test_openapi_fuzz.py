"""Schemathesis over `/openapi.json`, against a real server: requests made from the schema, valid and
invalid ones, to every operation, with no token and with the admin's, answer no 5xx, and every answer
conforms to the schema (a documented status, its media type, its body's schema, its required headers).

Bounded and deterministic: EXAMPLES cases per operation and caller, hypothesis derandomised, no
example database. The operations are driven one by one through `APIOperation.as_strategy` (schemathesis's
pytest plugin cannot load a schema from a fixture under pytest 9.2), and every operation's failure is
reported, not only the first.
"""

from __future__ import annotations

import hypothesis
import pytest
import schemathesis
from hypothesis import strategies as st
from schemathesis import GenerationMode
from schemathesis.checks import not_a_server_error
from schemathesis.specs.openapi.checks import (
    content_type_conformance,
    response_headers_conformance,
    response_schema_conformance,
    status_code_conformance,
)

from server.core.config import Settings
from tests.conftest import ADMIN_TOKEN, LiveServer

pytestmark = pytest.mark.slow
CHECKS = [not_a_server_error, status_code_conformance, content_type_conformance, response_schema_conformance,
          response_headers_conformance]
EXAMPLES = 10
"""Cases per operation and caller, valid and invalid ones together."""


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    url = f"sqlite:///{tmp_path_factory.mktemp('fuzz') / 'study.db'}"
    with LiveServer(Settings(database_url=url, admin_token=ADMIN_TOKEN)) as live:
        yield live


def failure(operation, headers: dict | None) -> str | None:
    """The first failing case of `operation` (hypothesis's shrunk report), or None."""
    cases = st.one_of(operation.as_strategy(generation_mode=GenerationMode.POSITIVE),
                      operation.as_strategy(generation_mode=GenerationMode.NEGATIVE))

    @hypothesis.given(case=cases)
    @hypothesis.settings(max_examples=EXAMPLES, derandomize=True, database=None, deadline=None,
                         suppress_health_check=list(hypothesis.HealthCheck), phases=[
                             hypothesis.Phase.explicit, hypothesis.Phase.generate, hypothesis.Phase.shrink])
    def check(case) -> None:
        case.call_and_validate(headers=headers, checks=CHECKS, timeout=30)

    try:
        check()
    except Exception as exc:  # noqa: BLE001 - a check's failure group, or an error calling the server
        return f"{operation.label}: {exc}"
    return None


@pytest.mark.parametrize("caller", ["anonymous", "admin"])
def test_every_answer_conforms_to_the_schema_and_none_is_5xx(server, caller):
    schema = schemathesis.openapi.from_url(f"{server.url}/openapi.json")
    headers = {"Authorization": f"Bearer {ADMIN_TOKEN}"} if caller == "admin" else None
    operations = [result.ok() for result in schema.get_all_operations()]
    assert len(operations) > 25  # every route of the API, not an empty or partial schema
    failures = [f for f in (failure(op, headers) for op in operations) if f]
    assert failures == [], "\n\n".join(failures)
