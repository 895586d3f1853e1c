"""The replay's timeline of a 3-minute live session (5,400 decisions): how long GET .../timeline takes.

Makes the session offline, as tests.factories.synthetic_robot_export does: a COACH session (or
--algorithm tamer) trained on the follow behaviour for --seconds by the simulated trainer
(study.live.offline_trainer: bouts, pauses, every press an event), stored by the live store's own
functions in a new SQLite file. Then serves that database (a real uvicorn, as the tests' LiveServer)
as `coachlab serve` does (prepare_replays: its sweep finds the released session and stores its
timeline; timed from the server's start until the timeline is stored), signs in as the console does
(GET /api/admin/whoami), waits --after seconds (a researcher finding the session), then times GET
/api/admin/live-sessions/{id}/timeline from request to the whole body read: the first call reads the
stored timeline, the later ones are the app's kept copy. With --rerun the server does not prepare
replays: the first call re-runs the session (study.live.replay, in the app's process for replays),
as a session still driven is replayed. Prints the
decisions, presses, the body's size and the times, wall-clock, and this process's CPU (the server
runs in it; the replay itself runs in the replays' process, so this is what the serving interpreter,
the one that ticks live sessions, spent).

    .venv/bin/python tests/bench/bench_timeline.py [--seconds 180] [--algorithm coach] [--repeats 3] [--after 5] [--rerun]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import httpx

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the checkout, for the tests' own helpers
from server.core.config import Settings  # noqa: E402
from server.core.db import make_engine  # noqa: E402
from server.core.migrate import upgrade  # noqa: E402
from study.robot.turtlebot import DT  # noqa: E402
from tests.conftest import LiveServer  # noqa: E402
from tests.factories import offline_session, stored_timeline  # noqa: E402

ADMIN = "bench-admin-token-0123456789abcdefghijklmnop"


def build(database_url: str, algorithm: str, seconds: float, seed: int = 11) -> str:
    engine = make_engine(database_url)
    upgrade(engine)
    engine.dispose()
    return offline_session(database_url, seconds=seconds, seed=seed, algorithm=algorithm, label="bench",
                           limit_step=int(round(seconds / DT)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=180.0)
    parser.add_argument("--algorithm", choices=("coach", "tamer"), default="coach")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--after", type=float, default=5.0,
                        help="seconds between signing in (GET /api/admin/whoami) and asking for the timeline")
    parser.add_argument("--rerun", action="store_true",
                        help="a server that does not prepare replays: the first call re-runs the session")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        url = f"sqlite:///{Path(tmp) / 'timeline.db'}"
        t0 = time.perf_counter()
        session_id = build(url, args.algorithm, args.seconds)
        made = time.perf_counter() - t0
        t0 = time.perf_counter()
        with LiveServer(Settings(database_url=url, admin_token=ADMIN, prepare_replays=not args.rerun)) as server, \
                httpx.Client(base_url=server.url, timeout=120) as client:
            prepared = None
            if not args.rerun:
                stored_timeline(url, session_id)
                prepared = time.perf_counter() - t0
            signed_in = client.get("/api/admin/whoami", headers={"Authorization": f"Bearer {ADMIN}"})
            assert signed_in.status_code == 200, signed_in.text
            time.sleep(args.after)  # the researcher finds the session: meanwhile the replays' process starts
            times, cpu = [], []
            for _ in range(1 + args.repeats):
                t0, c0 = time.perf_counter(), time.process_time()
                r = client.get(f"/api/admin/live-sessions/{session_id}/timeline",
                               headers={"Authorization": f"Bearer {ADMIN}"})
                body = r.content
                times.append(time.perf_counter() - t0)
                cpu.append(time.process_time() - c0)
                assert r.status_code == 200, r.text
            timeline = r.json()
    print(f"timeline of a {args.seconds:g}-second {args.algorithm} session ({len(timeline['decisions'])} decisions, "
          f"{len(timeline['presses'])} presses, made offline in {made:.1f} s): {len(body) / 1024:.0f} KB; "
          + ("" if prepared is None else f"stored by the server {prepared:.1f} s after it started; ")
          + f"first ({'the replay' if args.rerun else 'the stored timeline'}) {times[0] * 1000:.0f} ms, then (kept) "
          f"{', '.join(f'{t * 1000:.0f}' for t in times[1:])} ms; the CPU of this process (server and client): "
          f"first {cpu[0] * 1000:.0f} ms, then {', '.join(f'{c * 1000:.0f}' for c in cpu[1:])} ms "
          f"(load average {os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    main()
