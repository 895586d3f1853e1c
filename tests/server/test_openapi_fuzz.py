"""Schemathesis over `/openapi.json` as an outside client runs it: its command line with every check
(`--checks all`) and every phase (examples, coverage, fuzzing, stateful) against a real `coachlab serve`
process, with the admin token the server printed as a header, and with no token. Zero failures: every
answer is documented (status, media type, body, headers), a body the schema admits is not refused as
invalid (422) nor one it refuses accepted, a 405 names the path's methods in `Allow`, and a route
documented as needing a token refuses a request without one.

Bounded and reproducible: EXAMPLES cases per operation, a fixed seed, no example database. The issue's
run, by hand, used 40 examples and a random seed (docs/notebook/openapi.md).
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest

from tests.conftest import free_port

pytestmark = pytest.mark.slow
BIN = Path(sys.executable).parent
EXAMPLES = {"admin": 40, "anonymous": 20}
"""Cases per operation (schemathesis's --max-examples); the anonymous run meets most routes' 401 only."""
SEED = 2017


@pytest.fixture(scope="module")
def serving(tmp_path_factory):
    """`coachlab serve` on a new SQLite database, as a researcher starts it: (url, the admin token it printed)."""
    folder = tmp_path_factory.mktemp("fuzz")
    port, log = free_port(), folder / "serve.log"
    env = {k: v for k, v in os.environ.items() if not k.startswith("COACHLAB_")}
    proc = subprocess.Popen([BIN / "coachlab", "serve", "--port", str(port), "--database-url",
                             f"sqlite:///{folder / 'study.db'}"], stdout=log.open("wb"), stderr=subprocess.STDOUT,
                            env=env, cwd=folder)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 90  # a busy shared machine can take that long to import and start
    while True:
        try:
            if httpx.get(f"{url}/healthz", timeout=1).status_code == 200:
                break
        except httpx.TransportError:
            pass
        if time.monotonic() > deadline or proc.poll() is not None:
            proc.kill()
            raise RuntimeError(f"coachlab serve did not come up:\n{log.read_text(errors='replace')}")
        time.sleep(0.1)
    token = re.search(r"^Admin token: +(\S+)", log.read_text(), re.MULTILINE).group(1)
    yield url, token
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=30)


@pytest.mark.parametrize("caller", ["admin", "anonymous"])
def test_schemathesis_finds_nothing_with_every_check_and_phase(serving, caller, tmp_path):
    url, token = serving
    operations = sum(len(item) for item in httpx.get(f"{url}/openapi.json").json()["paths"].values())
    command = [str(BIN / "schemathesis"), "run", f"{url}/openapi.json", "--checks", "all",
               "--phases", "examples,coverage,fuzzing,stateful", "--max-examples", str(EXAMPLES[caller]),
               "--seed", str(SEED), "--generation-database", "none", "--no-color", "--request-timeout", "30",
               *(["-H", f"Authorization: Bearer {token}"] if caller == "admin" else [])]
    run = subprocess.run(command, capture_output=True, text=True, cwd=tmp_path, timeout=600)
    out = run.stdout + run.stderr
    assert run.returncode == 0, out
    assert re.search(rf"Selected: {operations}/{operations}\s+Tested: {operations}\b", out), out
    assert re.search(r"✅\s+Stateful \(in [^)]+\)\s+Scenarios:\s+[1-9]", out), out  # the stateful phase ran and passed
    cases = re.search(r"(\d+) generated, (\d+) passed", out)
    assert cases and cases[1] == cases[2] and int(cases[1]) > 10 * operations, out
