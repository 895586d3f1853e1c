"""The monitor's event stream: how long after an answer's commit the stream shows it (the API's side).

Serves a new SQLite database (a real uvicorn, as the tests' LiveServer; or --database-url, an empty
database), makes and opens a dog study, reads GET /api/admin/studies/{slug}/events with the admin
token, and has --participants participants give --answers answers in turn, a pause of 0.2-0.6 s
between two (so each is seen on its own). An answer's latency runs from its 201 (the commit is
before it) to the first `monitor` event that shows its participant at the next trial (0 when
that event came before the 201 did). Prints the
median, p95 and worst, wall-clock. The console's page adds its own drawing to this (the pages'
browser test measures that end to end).

    .venv/bin/python tests/bench/bench_events.py [--answers 50] [--participants 5] [--database-url URL]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

import httpx

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the checkout, for the tests' own helpers
from server.core.config import Settings  # noqa: E402
from tests.conftest import LiveServer  # noqa: E402
from tests.factories import answer, current_trial  # noqa: E402

ADMIN = "bench-admin-token-0123456789abcdefghijklmnop"
HEADERS = {"Authorization": f"Bearer {ADMIN}"}


def read(url: str, into: list, stop: threading.Event) -> None:
    """Every monitor event's (arrival, {participant: trial}) until `stop` (seen at the next line)."""
    with httpx.Client(timeout=60) as client, client.stream("GET", url, headers={**HEADERS, "Accept": "text/event-stream"}) as r:
        assert r.status_code == 200, r.read()
        for line in r.iter_lines():
            if line.startswith("data: "):
                body = json.loads(line[6:])
                into.append((time.monotonic(), {p["participant_id"]: p["trial"] for p in body["present"]}))
            if stop.is_set():
                return


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--answers", type=int, default=50)
    parser.add_argument("--participants", type=int, default=5)
    parser.add_argument("--database-url", help="an empty database (default: a new SQLite file)")
    args = parser.parse_args()
    if args.answers < 1 or args.participants < 1:
        parser.error("--answers and --participants must be at least 1")
    rng = random.Random(0)
    with tempfile.TemporaryDirectory() as tmp:
        url = args.database_url or f"sqlite:///{Path(tmp) / 'events.db'}"
        with LiveServer(Settings(database_url=url, admin_token=ADMIN)) as server, \
                httpx.Client(base_url=server.url, timeout=60) as client:
            assert client.post("/api/admin/studies", json={"slug": "bench", "kind": "dog"}, headers=HEADERS).status_code == 201
            assert client.patch("/api/admin/studies/bench", json={"status": "open"}, headers=HEADERS).status_code == 200
            people = [client.post("/api/studies/bench/participants", json={"platform": "direct"}).json()
                      for _ in range(args.participants)]
            done = {p["participant_id"]: 0 for p in people}
            events, stop = [], threading.Event()
            reader = threading.Thread(target=read, args=(f"{server.url}/api/admin/studies/bench/events", events, stop),
                                      daemon=True)
            reader.start()
            while not events:
                time.sleep(0.05)
            latencies = []
            for k in range(args.answers):
                me = people[k % len(people)]
                pid = me["participant_id"]
                trial = current_trial(client, me)
                sent = time.monotonic()
                r = answer(client, me, trial, float(rng.randint(-50, 50)))
                committed = time.monotonic()
                assert r.status_code == 201, r.text
                done[pid] += 1
                while True:
                    seen = [t for t, trials in events[:] if t >= sent and trials.get(pid) == done[pid] + 1]
                    if seen:  # an event before the 201 reached the client counts as 0
                        latencies.append(max(0.0, seen[0] - committed))
                        break
                    if time.monotonic() - committed > 30:
                        raise SystemExit(f"answer {k + 1}: no event showed it within 30 s")
                    time.sleep(0.01)
                time.sleep(rng.uniform(0.2, 0.6))
            stop.set()
    ms = sorted(x * 1000 for x in latencies)
    p95 = ms[min(len(ms) - 1, int(round(0.95 * (len(ms) - 1))))]
    print(f"event stream, {len(ms)} answers of {args.participants} participants on {url.split(':')[0]}: from the "
          f"answer's 201 to the event showing it median {statistics.median(ms):.0f} ms, p95 {p95:.0f} ms, "
          f"worst {ms[-1]:.0f} ms (load average {os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    main()
