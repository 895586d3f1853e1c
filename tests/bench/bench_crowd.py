"""Throughput of the study API under a synthetic crowd: responses/s by concurrency.

Runs `study.dog.crowd.run_crowd` against a real uvicorn (in a thread, access log off,
a fresh SQLite file per run) or against `--url`. Prints one line per concurrency.
The machine's 2 cores are shared with the server thread and other work, so the
figures are pessimistic for a real deployment.

    .venv/bin/python tests/bench/bench_crowd.py [--participants 30] [--concurrency 1 5 10 20] [--url URL]
"""

from __future__ import annotations

import argparse
import socket
import tempfile
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import uvicorn

from server.core.app import create_app
from server.core.config import Settings
from study.dog.crowd import run_crowd


@contextmanager
def live_server(database_url: str):
    app = create_app(Settings(database_url=database_url, admin_token="bench-admin-token-0123456789abcdef"))
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    server = uvicorn.Server(uvicorn.Config(app, log_level="warning", access_log=False))
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    while not server.started:
        time.sleep(0.05)
    try:
        yield f"http://127.0.0.1:{sock.getsockname()[1]}"
    finally:
        server.should_exit = True
        thread.join(timeout=10)
        sock.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--participants", type=int, default=30)
    parser.add_argument("--concurrency", type=int, nargs="+", default=[1, 5, 10, 20])
    parser.add_argument("--trainer", default="policy-dependent")
    parser.add_argument("--url", help="bench this server instead of an in-process one")
    args = parser.parse_args()
    print(f"crowd of {args.participants} ({args.trainer}); server: {args.url or 'in-process uvicorn + SQLite'}")
    for concurrency in args.concurrency:
        with tempfile.TemporaryDirectory() as tmp:
            if args.url:
                result = run_crowd(args.url, args.participants, trainer=args.trainer, concurrency=concurrency)
            else:
                with live_server(f"sqlite:///{Path(tmp) / 'bench.db'}") as url:
                    result = run_crowd(url, args.participants, trainer=args.trainer, concurrency=concurrency)
        print(f"concurrency {concurrency:3d}: {result.completed}/{result.participants} completed, "
              f"{result.responses} responses in {result.seconds:6.2f} s = {result.responses_per_s:7.1f} responses/s"
              f"{'  errors: ' + str(len(result.errors)) if result.errors else ''}")


if __name__ == "__main__":
    main()
