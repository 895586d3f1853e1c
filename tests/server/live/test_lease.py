"""The database lease that keeps two workers from running one live session (SQLite and PostgreSQL)."""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time

import httpx
import pytest

from server.core.db import make_engine, make_session_factory
from server.core.migrate import upgrade
from server.live import store
from tests.conftest import free_port, fresh_postgres_database
from tests.factories import LiveSocket, bearer, live_session
from tests.server.test_serve_crash import start_server


@pytest.fixture
def sessions(fresh_database_url):
    engine = make_engine(fresh_database_url)
    upgrade(engine)
    yield make_session_factory(engine)
    engine.dispose()


def lease(factory, session_id, owner, seconds=5.0):
    with factory() as s, s.begin():
        return store.take_lease(session=s, session_id=session_id, owner=owner, seconds=seconds)


def test_one_holder_at_a_time_and_a_batch_needs_the_lease(sessions):
    with sessions() as s, s.begin():
        row, _ = store.new_session(session=s, algorithm="coach", seed=1, label=None)
    me, other = store.worker_name(), store.worker_name()  # this process, twice: both alive
    assert lease(sessions, row.id, me) is None
    assert lease(sessions, row.id, other) == me          # held by a live process: refused
    assert lease(sessions, row.id, me) is None            # renewing one's own is fine
    with pytest.raises(store.LeaseLost), sessions() as s, s.begin():
        store.write(session=s, batch=store.Batch(row.id, other, state={"step": 0}))
    with sessions() as s, s.begin():                      # a batch that does not follow on from the log
        with pytest.raises(store.OutOfStep):
            store.write(session=s, batch=store.Batch(row.id, me, first_step=31, actions="0" * 30, state={"step": 60}))
    with sessions() as s, s.begin():                      # the holder releases it with its last batch
        store.write(session=s, batch=store.Batch(row.id, me, actions="01234", state={"step": 5}, lease_seconds=None))
    with sessions() as s, s.begin():
        assert store.find(session=s, session_id=row.id).step == 5
    assert lease(sessions, row.id, other) is None


def test_a_batch_is_seen_by_the_session_that_wrote_it(sessions):
    """store.write runs Core statements; a row the caller's Session holds reads the batch's state after it."""
    me = store.worker_name()
    with sessions() as s, s.begin():
        row, _ = store.new_session(session=s, algorithm="coach", seed=3, label=None)
        assert store.take_lease(session=s, session_id=row.id, owner=me, seconds=5.0) is None  # pending, not flushed
        store.write(session=s, batch=store.Batch(row.id, me, actions="0123", state={"step": 4, "n_plus1": 2},
                                                 lease_seconds=5.0))
        assert (row.step, row.n_plus1, row.lease_owner) == (4, 2, me)
        store.write(session=s, batch=store.Batch(row.id, me, first_step=5, actions="4", state={"step": 5},
                                                 lease_seconds=None))
        assert (row.step, row.lease_owner) == (5, None)
    with sessions() as s, s.begin():
        assert store.find(session=s, session_id=row.id).step == 5


def test_an_expired_lease_or_a_dead_holder_on_this_machine_is_taken_at_once(sessions):
    with sessions() as s, s.begin():
        row, _ = store.new_session(session=s, algorithm="tamer", seed=2, label=None)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    ghost = f"{store.HOST}:{dead.pid}:0000"  # a worker that was SIGKILLed: its pid is gone
    assert lease(sessions, row.id, ghost, seconds=60) is None
    me = store.worker_name()
    assert lease(sessions, row.id, me) is None       # the ghost's 60 s lease does not hold it up
    with sessions() as s, s.begin():
        store.write(session=s, batch=store.Batch(row.id, me, state={"step": 0}, lease_seconds=None))
    elsewhere = "another-host:1:0000"               # another machine: trusted until its lease runs out
    assert lease(sessions, row.id, elsewhere, seconds=0.3) is None
    assert lease(sessions, row.id, me) == elsewhere
    time.sleep(0.4)
    assert lease(sessions, row.id, me) is None


@pytest.mark.slow
def test_two_workers_never_run_one_session_and_either_continues_it(postgres_server, tmp_path):
    url, drop = fresh_postgres_database(postgres_server)
    port = free_port()
    base = f"http://127.0.0.1:{port}"
    proc = start_server(url, port, tmp_path / "serve.log", workers=2)
    try:
        with httpx.Client(base_url=base, timeout=30) as c:
            made = live_session(c, seed=3)
        with LiveSocket(base, made) as driver:
            driver.frame(lambda f: f["step"] >= 10)
            codes: list = []
            # newcomers land on either worker: at once (the same one) or after waiting out the lease (the other)
            threads = [threading.Thread(target=lambda: codes.append(LiveSocket(base, made).closed_with(30)[0]))
                       for _ in range(6)]
            for t in threads:
                t.start()
            for t in threads:
                t.join()
            assert codes == [4409] * 6
            last = driver.frame()["step"]
            assert last >= 10
        for _ in range(3):  # each reconnect lands on some worker and continues where the last stopped
            with LiveSocket(base, made) as again:
                back = again.frame()
                assert back["step"] >= last
                last = again.frame(lambda f: f["step"] >= back["step"] + 15)["step"]
        # the last driver's worker stores its final batch just after the socket closes, and the
        # status may come from the other worker, which reads the database: it catches up at once
        deadline = time.monotonic() + 10
        while True:
            got = httpx.get(f"{base}/api/live-sessions/{made['session_id']}", headers=bearer(made["token"])).json()
            if got["step"] >= last or time.monotonic() > deadline:
                break
            time.sleep(0.1)
        assert got["step"] >= last
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)
        drop()


def test_a_stored_session_is_rebuilt_with_its_readings_robot(sessions):
    """build() (recovery, replay) gives the session its stored robot: the authors' tiles on the slower base."""
    with sessions() as s, s.begin():
        authors, _ = store.new_session(session=s, algorithm="coach", seed=3, label=None, reading="authors")
        paper, _ = store.new_session(session=s, algorithm="tamer", seed=3, label=None)
    with sessions() as s:
        live = store.build(store.find(session=s, session_id=authors.id))
        assert (live.env.config.features, live.env.config.command_period, live.agent.config.greedy) == ("tiles", 0.2, True)
        assert live.env.observation_space.shape == (72,) and live.agent.model.W.shape == (5, 72)
        old = store.find(session=s, session_id=paper.id)
        old.robot_config = None  # a session made before readings: the default robot
        assert store.build(old).env.config.features == "paper"
