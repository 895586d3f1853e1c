"""The live writer's cost: CPU time per batch stored (server.live.store.write), SQLite and PostgreSQL.

Each of `--sessions` sessions stores `--rounds` batches shaped as a driver's are at the
defaults (one feedback event with its credit, 30 decisions, the counters, a lease
renewal), in transactions of 1 and of 4 batches as the writer groups them. CPU time
of this thread (time.thread_time): the writer runs on a thread sharing the interpreter
with the ticking sessions, so its CPU is what it takes from them. Wall time is printed
beside it. It uses only store.new_session, store.Batch and store.write, so the same
script times an older checkout on `PYTHONPATH` too.

    .venv/bin/python tests/bench/bench_writer.py [--sessions 30] [--rounds 60]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the checkout, for the tests' own helpers
from server.core.db import Base, make_engine, make_session_factory  # noqa: E402
from server.live import store  # noqa: E402
from study.agents.feedback import Credit  # noqa: E402
from study.live import Event, Outcome  # noqa: E402
from tests.conftest import PG_SERVER, fresh_postgres_database  # noqa: E402

OWNER = "bench:1:writer"


def bench(database_url: str, group: int, n_sessions: int, rounds: int) -> tuple[float, float]:
    """(CPU seconds, wall seconds) per batch."""
    engine = make_engine(database_url)
    Base.metadata.create_all(engine)
    factory = make_session_factory(engine)
    with factory() as s, s.begin():
        ids = []
        for k in range(n_sessions):
            row, _ = store.new_session(session=s, algorithm="coach", seed=k, label=None)
            row.lease_owner = OWNER
            ids.append(row.id)
    step, seq = dict.fromkeys(ids, 0), dict.fromkeys(ids, 0)

    def batch(session_id: str) -> store.Batch:
        outcome = Outcome(Event("feedback", value=1.0), step[session_id] + 3)
        outcome.credit = Credit(1.0, 6, (0.2,) * 5, trace=0.95)
        seq[session_id] += 1
        b = store.Batch(session_id, OWNER, [(seq[session_id], outcome)], step[session_id] + 1, seq[session_id] - 1,
                        "0123401234" * 3, {"step": step[session_id] + 30, "t": 1.0, "paused": False, "mode": "train",
                                           "n_plus1": seq[session_id], "n_plus4": 0, "n_minus1": 0,
                                           "n_events": seq[session_id]}, lease_seconds=5.0)
        step[session_id] += 30
        return b

    cpu = wall = 0.0
    for _ in range(rounds):
        for g in range(0, n_sessions, group):
            batches = [batch(i) for i in ids[g:g + group]]
            c0, w0 = time.thread_time(), time.perf_counter()
            with factory() as s, s.begin():
                for b in batches:
                    store.write(session=s, batch=b)
            cpu += time.thread_time() - c0
            wall += time.perf_counter() - w0
    engine.dispose()
    return cpu / (rounds * n_sessions), wall / (rounds * n_sessions)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sessions", type=int, default=30)
    parser.add_argument("--rounds", type=int, default=60)
    args = parser.parse_args()
    print(f"{Path(store.__file__).parents[2]}: {args.sessions} sessions x {args.rounds} batches; "
          f"load average {' '.join(Path('/proc/loadavg').read_text().split()[:3])}")
    with tempfile.TemporaryDirectory() as tmp:
        for group in (1, 4):
            cpu, wall = bench(f"sqlite:///{Path(tmp) / f'writer{group}.db'}", group, args.sessions, args.rounds)
            print(f"  SQLite, {group} per transaction: {1e3 * cpu:.2f} ms CPU, {1e3 * wall:.2f} ms wall per batch")
    for group in (1, 4):
        url, drop = fresh_postgres_database(PG_SERVER)
        try:
            cpu, wall = bench(url, group, args.sessions, args.rounds)
        finally:
            drop()
        print(f"  PostgreSQL, {group} per transaction: {1e3 * cpu:.2f} ms CPU, {1e3 * wall:.2f} ms wall per batch")


if __name__ == "__main__":
    main()
