"""Live sessions under load: N sessions over real WebSockets, each pressing feedback about once a second.

Starts `coachlab serve` (one worker on SQLite, or two on a fresh PostgreSQL database),
creates the sessions, drives them all from one asyncio client for `--seconds` after a
warm-up, and prints per configuration: sessions, workers, frames/s per session (received),
tick lateness p50 / p99 / max per worker (the server's own deadline clock), payload
bytes/s per session (the socket is not compressed), and each worker's CPU use, also per tick
(all the worker did divided by its ticks: a busy machine distorts it less than lateness).
Each worker holds the server's default COACHLAB_LIVE_MAX_SESSIONS (or N / workers if
that is more) and a page it turns away (4503) connects again, as the live page does, so
the kernel's uneven split of connections between workers is capped as in production.
The client runs on the same two cores (in a real study the pages run on the participants'
machines), so the figures are pessimistic; its frames/s per session and its own CPU say
whether it kept up and what it took, and the load average is printed beside the figures.
`--neighbour D` runs a busy process beside it all, busy a share D of every 10 ms: a noisy
neighbour, for how the figures hold when the server does not have the machine to itself.
`--watchers K [K ...]` runs each configuration once per K with K researchers watching every
session (WS /ws/watch/{id}, docs/console.md), each counting the frames and presses it gets; with
more than one K a summary follows: per K, each run's p99 and their median (give the Ks more than
once, `--watchers 0 5 0 5 0 5`, to interleave the runs on a shared machine).

    .venv/bin/python tests/bench/bench_live.py [--config 30x1 50x2] [--seconds 20] [--neighbour 0.5] [--watchers 0 5]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import httpx
import websockets

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the checkout, for the tests' own helpers
from server.core.config import Settings  # noqa: E402
from tests.conftest import PG_SERVER, free_port, fresh_postgres_database  # noqa: E402

COACHLAB = str(Path(sys.executable).with_name("coachlab"))
DEFAULT_MAX_SESSIONS = Settings.model_fields["live_max_sessions"].default  # what a worker holds unless told
FRAME, ACK, PRESS = '{"type":"frame"', '{"type":"ack"', '{"type":"press"'  # as server/live/messages.py writes them
ADMIN = "bench-admin-token-0123456789abcdefghijklmnop"


def serve(database_url: str, workers: int, max_sessions: int, log: Path) -> tuple[subprocess.Popen, str]:
    port = free_port()
    env = {**os.environ, "COACHLAB_ADMIN_TOKEN": ADMIN, "COACHLAB_LIVE_MAX_SESSIONS": str(max_sessions)}
    proc = subprocess.Popen([COACHLAB, "serve", "--port", str(port), "--database-url", database_url,
                             "--workers", str(workers)], stdout=log.open("wb"), stderr=subprocess.STDOUT, env=env)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        try:
            if httpx.get(f"{url}/healthz", timeout=2).status_code == 200 and \
                    log.read_text(errors="replace").count("Application startup complete") >= workers:
                return proc, url
        except httpx.TransportError:
            pass
        time.sleep(0.2)
    proc.kill()
    raise RuntimeError(f"coachlab serve did not come up:\n{log.read_text(errors='replace')}")


def worker_stats(url: str, workers: int, reset: bool) -> dict[str, dict]:
    """Each worker's /api/admin/live-stats (new connections until every worker has answered)."""
    seen: dict[str, dict] = {}
    for _ in range(200):
        with httpx.Client(timeout=60) as c:  # a fresh connection: the kernel picks a worker
            r = c.get(f"{url}/api/admin/live-stats", params={"reset": reset},
                      headers={"Authorization": f"Bearer {ADMIN}"}).json()
        seen.setdefault(r["worker"], r)
        if len(seen) == workers:
            break
    return seen


async def session_client(url: str, session: dict, stop: asyncio.Event, tally: dict) -> None:
    """One page: frames in, a press about once a second; a 4503 (this worker is full) is retried as the
    page retries it (the page waits 5 s, this client 0.5 s), so the kernel gets to pick the other worker."""
    ws_url = url.replace("http://", "ws://") + f"/ws/live/{session['session_id']}?token={session['token']}"
    rng = random.Random(session["session_id"])
    while not stop.is_set():
        try:
            await _page(ws_url, rng, stop, tally)
            return
        except websockets.ConnectionClosed as exc:
            if exc.rcvd is None or exc.rcvd.code != 4503:
                raise
            tally["full"] += 1
            await asyncio.sleep(0.5)


async def _page(ws_url: str, rng: random.Random, stop: asyncio.Event, tally: dict) -> None:
    async with websockets.connect(ws_url, open_timeout=60, max_queue=None) as ws:
        next_press = time.monotonic() + rng.uniform(0.5, 1.5)
        while not stop.is_set():
            try:
                message = await asyncio.wait_for(ws.recv(), timeout=1.0)
            except asyncio.TimeoutError:
                continue
            if tally["counting"]:  # told apart by their opening, not parsed: the client shares the server's cores
                tally["bytes"] += len(message)
                tally["frames"] += message.startswith(FRAME)
                tally["acks"] += message.startswith(ACK)
            if time.monotonic() >= next_press:
                await ws.send(json.dumps({"type": "feedback", "value": rng.choice((1, 1, -1, 4))}))
                next_press += rng.uniform(0.5, 1.5)
                tally["presses"] += tally["counting"]


async def watcher_client(url: str, session: dict, stop: asyncio.Event, tally: dict) -> None:
    """One researcher watching the session: frames and presses in, nothing out."""
    ws_url = url.replace("http://", "ws://") + f"/ws/watch/{session['session_id']}?token={ADMIN}"
    async with websockets.connect(ws_url, open_timeout=60, max_queue=None) as ws:
        while not stop.is_set():
            try:
                message = await asyncio.wait_for(ws.recv(), timeout=1.0)
            except asyncio.TimeoutError:
                continue
            if tally["counting"]:
                tally["watched_frames"] += message.startswith(FRAME)
                tally["watched_presses"] += message.startswith(PRESS)


async def drive(url: str, sessions: list[dict], warmup: float, seconds: float, workers: int, watchers: int) -> dict:
    stop = asyncio.Event()
    tally = {"counting": False, "bytes": 0, "frames": 0, "acks": 0, "presses": 0, "full": 0,
             "watched_frames": 0, "watched_presses": 0}
    tasks = [asyncio.create_task(watcher_client(url, s, stop, tally)) for s in sessions for _ in range(watchers)]
    tasks += [asyncio.create_task(session_client(url, s, stop, tally)) for s in sessions]
    await asyncio.sleep(warmup)
    await asyncio.to_thread(worker_stats, url, workers, True)
    load_before = Path("/proc/loadavg").read_text().split()[:3]
    tally["counting"] = True
    t0, cpu0 = time.monotonic(), time.process_time()
    await asyncio.sleep(seconds)
    tally["counting"] = False
    elapsed, client_cpu = time.monotonic() - t0, time.process_time() - cpu0
    stats = await asyncio.to_thread(worker_stats, url, workers, False)
    stop.set()
    results = await asyncio.gather(*tasks, return_exceptions=True)
    failed = [f"{type(r).__name__}: {r}"[:160] for r in results if isinstance(r, BaseException)]
    return {"tally": tally, "elapsed": elapsed, "client_cpu": client_cpu, "stats": stats, "failed": failed,
            "load": (load_before, Path("/proc/loadavg").read_text().split()[:3])}


def run(n: int, workers: int, seconds: float, warmup: float, watchers: int = 0) -> list[tuple[float, float]]:
    """One configuration's run, printed; each worker's (p99 lateness ms, CPU ms per tick)."""
    with tempfile.TemporaryDirectory() as tmp:
        drop = None
        if workers == 1:
            database_url = f"sqlite:///{Path(tmp) / 'live.db'}"
        else:
            database_url, drop = fresh_postgres_database(PG_SERVER)
        proc, url = serve(database_url, workers, max_sessions=max(DEFAULT_MAX_SESSIONS, -(-n // workers)),
                          log=Path(tmp) / "serve.log")
        try:
            with httpx.Client(base_url=url, timeout=60) as c:
                sessions = [c.post("/api/live-sessions", json={"algorithm": "coach" if k % 2 == 0 else "tamer",
                                                               "seed": k}).json() for k in range(n)]
            r = asyncio.run(drive(url, sessions, warmup, seconds, workers, watchers))
        finally:
            proc.send_signal(signal.SIGTERM)
            proc.wait(timeout=60)
            if drop is not None:
                drop()
    t, el = r["tally"], r["elapsed"]
    print(f"\n{n} sessions on {workers} worker(s) ({'SQLite' if workers == 1 else 'PostgreSQL'}), {watchers} watcher(s) "
          f"each, {el:.1f} s measured"
          f" after {warmup:g} s warm-up; load average {' '.join(r['load'][0])} before, {' '.join(r['load'][1])} after")
    print(f"  frames/s per session {t['frames'] / el / n:.1f}; payload {t['bytes'] / el / n / 1024:.1f} KB/s per session; "
          f"presses {t['presses']} sent, {t['acks']} acked in the window; 4503s retried {t['full']}; "
          f"client failures {len(r['failed'])}; the client's CPU {100 * r['client_cpu'] / el:.0f} % of a core")
    if watchers:
        print(f"  {watchers} watcher(s) per session: frames/s per watcher {t['watched_frames'] / el / n / watchers:.1f}, "
              f"presses seen {t['watched_presses']} ({t['watched_presses'] / watchers:.0f} per watcher)")
    for reason, count in Counter(r["failed"]).items():
        print(f"    {count} x {reason}")
    for worker, s in sorted(r["stats"].items()):
        late = s["lateness_ms"]
        print(f"  worker {worker}: {s['sessions']} sessions, {s['ticks']} ticks, lateness p50 {late['p50']:.2f} ms, "
              f"p99 {late['p99']:.2f} ms, max {late['max']:.1f} ms, skipped {s['skipped']}, frames dropped "
              f"{s['dropped']}, CPU {100 * s['cpu_seconds'] / s['seconds']:.0f} % of a core "
              f"({1000 * s['cpu_seconds'] / max(s['ticks'], 1):.2f} ms per tick)")
    return [(s["lateness_ms"]["p99"], 1000 * s["cpu_seconds"] / max(s["ticks"], 1)) for s in r["stats"].values()]


def summary(config: str, runs: dict[int, list[list[tuple[float, float]]]]) -> None:
    """Per number of watchers, the runs' p99s and their median: a K given more than once (--watchers 0 5 0 5)
    interleaves the runs, so a shared machine's slow spells fall on both sides."""
    print(f"\n{config}, by watchers per session (every run's worst worker):")
    for k, got in runs.items():
        p99 = [max(p for p, _ in w) for w in got]
        cpu = [max(c for _, c in w) for w in got]
        print(f"  {k} watcher(s): p99 lateness {', '.join(f'{p:.2f}' for p in p99)} ms, median {statistics.median(p99):.2f} ms; "
              f"CPU per tick median {statistics.median(cpu):.2f} ms")


NEIGHBOUR = """
import sys, time
busy = float(sys.argv[1]) * 0.01
while True:
    t = time.perf_counter()
    while time.perf_counter() - t < busy:
        pass
    time.sleep(0.01 - busy)
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", nargs="+", default=["30x1", "50x2"], help="SESSIONSxWORKERS, e.g. 30x1 50x2")
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--warmup", type=float, default=5.0)
    parser.add_argument("--neighbour", type=float, default=0.0, metavar="D",
                        help="run a process busy this share (0-1) of every 10 ms beside the benchmark")
    parser.add_argument("--watchers", type=int, nargs="+", default=[0], metavar="K",
                        help="researchers watching each session (each K a run of its own)")
    args = parser.parse_args()
    if not 0.0 <= args.neighbour < 1.0:
        parser.error("--neighbour must be at least 0 and below 1")
    neighbour = subprocess.Popen([sys.executable, "-c", NEIGHBOUR, str(args.neighbour)]) if args.neighbour else None
    try:
        for config in args.config:
            n, workers = (int(v) for v in config.split("x"))
            runs: dict[int, list] = {}
            for watchers in args.watchers:
                if neighbour is not None:
                    print(f"\n(a neighbour busy {100 * args.neighbour:.0f} % of a core runs beside it)", end="")
                runs.setdefault(watchers, []).append(run(n, workers, args.seconds, args.warmup, watchers))
            if len(args.watchers) > 1:
                summary(config, runs)
    finally:
        if neighbour is not None:
            neighbour.kill()


if __name__ == "__main__":
    main()
