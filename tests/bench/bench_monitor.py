"""The monitor of a study with 10,000 participants: how long `server.console.monitor.monitor` takes.

Builds a synthetic database (SQLite in a temporary folder, or --database-url, e.g. an empty
PostgreSQL database): one dog study with --participants participants, of whom 90% finished
(each with a questionnaire of four answers and a passed check), 8% are in it now part-way
through the trials and 2% dropped out 20 minutes ago (each with a failed check). Then times the
monitor (one read transaction, as GET /api/admin/studies/{slug}/monitor runs it, JSON encoding
of the response included) --repeats times and prints the median and the worst, wall-clock, and
this process's CPU. On PostgreSQL the new rows are ANALYZEd first, as autovacuum would have done by
then (--no-analyze: before; the planner then guesses and the monitor takes two to three times as long).

    .venv/bin/python tests/bench/bench_monitor.py [--participants 10000] [--repeats 20] [--database-url URL]
"""

from __future__ import annotations

import argparse
import os
import random
import secrets
import statistics
import tempfile
import time
from datetime import timedelta

from sqlalchemy import insert, text

from server.console.monitor import Medians, monitor
from server.console.schemas import Monitor
from server.core.db import make_engine, make_session_factory, utcnow
from server.core.migrate import upgrade
from server.participants.tables import FormAnswer, Participant
from server.studies.service import StudyProtocols, create_study


def build(database_url: str, n: int, seed: int = 0, analyze: bool = True) -> None:
    rng = random.Random(seed)
    engine = make_engine(database_url)
    upgrade(engine)
    now = utcnow()
    with make_session_factory(engine)() as session, session.begin():
        create_study(session=session, slug="bench", kind="dog")
        session.flush()
        people, forms = [], []
        for k in range(n):
            kind = "done" if k < 0.9 * n else "in" if k < 0.98 * n else "gone"
            start = now - timedelta(minutes=rng.uniform(25, 600) if kind == "done" else
                                    rng.uniform(0, 5) if kind == "in" else 20)
            pid = f"p{k:07d}"
            people.append(dict(id=pid, token_hash=secrets.token_hex(32), platform="prolific", worker_id=f"w{k}",
                               study="bench", condition=("improving", "steady", "degrading")[k % 3],
                               cohort="live" if k % 10 else "pilot", prior_label="x",
                               status="completed" if kind == "done" else "active", started_at=start,
                               completed_at=start + timedelta(minutes=rng.uniform(8, 20)) if kind == "done" else None,
                               completion_code="C", n_responses=rng.randrange(40) if kind != "done" else 40,
                               shown_index=None, shown_at=start + timedelta(seconds=30) if kind != "gone" else None))
            forms.append(dict(participant_id=pid, form="comprehension", attempt=1, item="avoid",
                              answer="The green squares" if kind != "gone" else "The yellow square",
                              correct=kind != "gone", answered_at=start))
            if kind == "done":
                forms += [dict(participant_id=pid, form="questionnaire", attempt=1, item=item, answer=str(rng.randrange(7)),
                               correct=None, answered_at=start + timedelta(minutes=8))
                          for item in ("learning", "change", "dog_owner", "strategy")]
        session.execute(insert(Participant), people)
        session.execute(insert(FormAnswer), forms)
    if engine.dialect.name == "postgresql" and analyze:  # what autovacuum does after so many new rows
        with engine.connect() as conn:
            conn.execute(text("ANALYZE"))
            conn.commit()
    engine.dispose()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--participants", type=int, default=10_000)
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--database-url", help="an empty database (default: a new SQLite file)")
    parser.add_argument("--no-analyze", action="store_true",
                        help="PostgreSQL: time it before the planner's statistics are gathered (ANALYZE, as "
                             "autovacuum runs it after so many new rows, is otherwise run once they are in)")
    args = parser.parse_args()
    folder = tempfile.mkdtemp()
    url = args.database_url or f"sqlite:///{os.path.join(folder, 'bench.db')}"
    build(url, args.participants, analyze=not args.no_analyze)
    engine = make_engine(url)
    sessions, studies, kept = make_session_factory(engine), StudyProtocols(), Medians()
    times, cpu = [], []
    for _ in range(args.repeats + 1):
        t0, c0 = time.perf_counter(), time.process_time()
        with sessions() as session, session.begin():
            body = Monitor(**monitor(session=session, slug="bench", studies=studies, kept=kept, active_minutes=30.0))
        body.model_dump_json()
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    engine.dispose()
    times, cpu = times[1:], cpu[1:]  # the first parses the protocol and computes the medians, kept from then on
    print(f"monitor of {args.participants} participants ({len(body.present)} in now, {body.dropped_count} dropped out, "
          f"{len(body.questionnaire)} questionnaire answers shown) on {url.split(':')[0]}: "
          f"median {statistics.median(times) * 1000:.1f} ms, worst {max(times) * 1000:.1f} ms over {args.repeats} runs; "
          f"this process's CPU: median {statistics.median(cpu) * 1000:.1f} ms "
          f"(load average {os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    main()
