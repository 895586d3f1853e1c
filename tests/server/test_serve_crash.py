"""End to end: a real `coachlab serve` process, killed with SIGKILL mid-study.

Participants register and answer concurrently; the server dies without warning; a new
process on the same database must hold every answer it acknowledged, and each
participant resumes at the first trial it has no stored answer for.
"""

from __future__ import annotations

import csv
import io
import os
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx
import pytest

from tests.conftest import free_port
from tests.factories import bearer, submit_questionnaire

COACHLAB = str(Path(sys.executable).with_name("coachlab"))
CRASH_ADMIN = "crash-test-admin-token-0123456789abcdef"
PARTICIPANTS = 12
KILL_AFTER_ACKS = 80


def start_server(database_url: str, port: int, log: Path, workers: int = 1, extra: list[str] = ()) -> subprocess.Popen:
    env = {**os.environ, "COACHLAB_ADMIN_TOKEN": CRASH_ADMIN}
    start = log.stat().st_size if log.exists() else 0  # a restart appends to the same log
    proc = subprocess.Popen([COACHLAB, "serve", "--port", str(port), "--database-url", database_url,
                             "--workers", str(workers), *extra],
                            stdout=log.open("ab"), stderr=subprocess.STDOUT, env=env)
    deadline = time.monotonic() + 90  # a busy shared machine can take that long to import and start
    healthy = False
    while time.monotonic() < deadline:
        try:
            healthy = httpx.get(f"http://127.0.0.1:{port}/healthz", timeout=1).status_code == 200
        except httpx.TransportError:
            healthy = False
        # every worker up, not only the first to answer (under load the others lag behind)
        if healthy and len(started_pids(log, start)) >= workers:
            return proc
        time.sleep(0.1)
    proc.kill()
    what = "answered /healthz but not all workers started" if healthy else "did not come up"
    raise RuntimeError(f"coachlab serve {what}:\n{log.read_text(errors='replace')}")


def started_pids(log: Path, start: int = 0) -> set[str]:
    """Worker pids from uvicorn's "Started server process [pid]" lines written after byte `start`."""
    with log.open("rb") as f:
        f.seek(start)
        text = f.read().decode(errors="replace")
    return {line.split("[")[1].split("]")[0] for line in text.splitlines() if "Started server process [" in line}


def value_for(participant_index: int, trial_index: int) -> float:
    return float((participant_index * 7 + trial_index * 3) % 101 - 50)


def exported(url: str) -> dict[str, list[dict]]:
    text = httpx.get(f"{url}/api/admin/export/responses.csv", headers=bearer(CRASH_ADMIN), timeout=30).text
    rows: dict[str, list[dict]] = {}
    for row in csv.DictReader(io.StringIO(text)):
        rows.setdefault(row["participant_id"], []).append(row)
    return rows


@pytest.mark.slow
def test_sigkill_loses_no_acknowledged_answer(fresh_database_url, tmp_path):
    port = free_port()
    url = f"http://127.0.0.1:{port}"
    log = tmp_path / "serve.log"
    proc = start_server(fresh_database_url, port, log)
    acked: dict[str, dict[tuple[int, int], float]] = {}
    in_flight: dict[str, tuple[int, int, float]] = {}
    lock = threading.Lock()
    ack_count = 0
    failures: list[str] = []  # assertions in threads would vanish: collect them instead

    with httpx.Client(base_url=url, timeout=30) as client:
        def join(i: int) -> dict:
            return client.post("/api/participants", json={"platform": "prolific", "worker_id": f"PID{i}",
                                                          "study_id": "S", "session_id": f"X{i}"}).json()

        with ThreadPoolExecutor(PARTICIPANTS) as pool:
            people = list(pool.map(join, range(PARTICIPANTS)))
    assert len({p["participant_id"] for p in people}) == PARTICIPANTS

    def train(i: int) -> None:
        nonlocal ack_count
        me = people[i]
        pid, headers = me["participant_id"], bearer(me["token"])
        acked[pid] = {}
        with httpx.Client(base_url=url, timeout=10) as client:
            try:
                while True:
                    trial = client.get(f"/api/participants/{pid}/trial", headers=headers).json()
                    if trial["phase"] in ("questionnaire", "done"):
                        return  # every trial answered
                    key, value = (trial["episode"], trial["step"]), value_for(i, trial["index"])
                    in_flight[pid] = (*key, value)
                    response = client.post(f"/api/participants/{pid}/responses", headers=headers,
                                           json={"episode": key[0], "step": key[1], "value": value})
                    if response.status_code != 201:
                        failures.append(f"{pid}: {response.status_code} {response.text}")
                        return
                    with lock:
                        acked[pid][key] = value
                        in_flight.pop(pid, None)
                        ack_count += 1
            except httpx.TransportError:
                return  # the server died under us

    threads = [threading.Thread(target=train, args=(i,)) for i in range(PARTICIPANTS)]
    for t in threads:
        t.start()
    deadline = time.monotonic() + 60
    while ack_count < KILL_AFTER_ACKS and time.monotonic() < deadline and any(t.is_alive() for t in threads):
        time.sleep(0.005)
    assert not failures, failures
    assert ack_count >= KILL_AFTER_ACKS, "the crowd never got far enough to kill the server mid-study"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    for t in threads:
        t.join()
    total_acked = sum(len(a) for a in acked.values())
    assert total_acked >= KILL_AFTER_ACKS

    proc = start_server(fresh_database_url, port, log)
    try:
        stored = exported(url)
        with httpx.Client(base_url=url, timeout=30) as client:
            for i, me in enumerate(people):
                pid = me["participant_id"]
                rows = {(int(r["episode"]), int(r["step"])): float(r["value"]) for r in stored.get(pid, [])}
                for key, value in acked[pid].items():
                    assert rows.get(key) == value, f"acknowledged answer {key} of {pid} lost"
                extra = set(rows) - set(acked[pid])
                assert extra <= ({in_flight[pid][:2]} if pid in in_flight else set())  # only the one in flight
                if pid in in_flight:  # the page resends an unacknowledged answer: stored once either way
                    episode, step, value = in_flight[pid]
                    again = client.post(f"/api/participants/{pid}/responses", headers=bearer(me["token"]),
                                        json={"episode": episode, "step": step, "value": value})
                    assert again.status_code == (200 if (episode, step) in rows else 201)
                    rows[(episode, step)] = value
                trial = client.get(f"/api/participants/{pid}/trial", headers=bearer(me["token"])).json()
                if trial["phase"] not in ("questionnaire", "done"):
                    assert trial["index"] == len(rows), f"{pid} resumes at the wrong trial"
                # a participant finishing after the restart: every answer lands once
                while trial["phase"] not in ("questionnaire", "done"):
                    value = value_for(i, trial["index"])
                    r = client.post(f"/api/participants/{pid}/responses", headers=bearer(me["token"]),
                                    json={"episode": trial["episode"], "step": trial["step"], "value": value})
                    assert r.status_code == 201
                    trial = client.get(f"/api/participants/{pid}/trial", headers=bearer(me["token"])).json()
                assert submit_questionnaire(client, me).status_code == 201
        final = exported(url)
        for i, me in enumerate(people):
            values = [float(r["value"]) for r in final[me["participant_id"]]]
            assert values == [value_for(i, k) for k in range(len(values))]
        summary = httpx.get(f"{url}/api/admin/summary", headers=bearer(CRASH_ADMIN)).json()
        assert sum(c["completed"] for c in summary["conditions"].values()) == PARTICIPANTS
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=15)


def descendants(pid: int) -> set[int]:
    """Every process below `pid` (from /proc: children, their children, ...)."""
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rpartition(")")[2].split()
        except OSError:
            continue
        children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    found, todo = set(), [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            if child not in found:
                found.add(child)
                todo.append(child)
    return found


def alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()[0] != "Z"
    except OSError:
        return False


def test_a_sigkilled_server_leaves_no_process_of_its_pools_behind(tmp_path):
    """The replays' process (started when a researcher signs in) and its forkserver end within seconds of the
    server's SIGKILL: they are not the killed process's children, so nothing else would end them."""
    port = free_port()
    proc = start_server(f"sqlite:///{tmp_path / 'study.db'}", port, tmp_path / "serve.log")
    try:
        assert httpx.get(f"http://127.0.0.1:{port}/api/admin/whoami", headers=bearer(CRASH_ADMIN)).status_code == 200
        deadline = time.monotonic() + 60
        while len(pool := descendants(proc.pid)) < 2:  # the forkserver and the replays' worker below it
            assert time.monotonic() < deadline, f"the replays' process did not start: {pool}"
            time.sleep(0.1)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    deadline = time.monotonic() + 20
    while left := [p for p in pool if alive(p)]:
        assert time.monotonic() < deadline, f"still running after the server's SIGKILL: {left}"
        time.sleep(0.2)
