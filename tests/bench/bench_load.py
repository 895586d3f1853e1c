"""The study server under a crowd, beside a bare FastAPI baseline in the same run.

Starts `coachlab serve` (and `baseline_app.py`) as subprocesses on 127.0.0.1, drives C
simulated participants for a bounded time with a lean asyncio HTTP/1.1 client (one
keep-alive connection each), each sending exactly the requests the study page sends
(static/dog/dog.js, direct link: `participant_path`; tests/static/test_dog_requests.py
records the page's own requests through a whole study and checks that the two agree):
the study, registration, the comprehension check, the first trial, one POST per answer
(its reply carries the next trial), the questionnaire and the completion code, then a
new participant. It prints requests/s, answers/s, p50/p99 of answers and registrations,
the server's CPU time per request (all its processes; a busy machine distorts it less
than throughput), errors by kind and the ratio of answers/s to the baseline's POST/s.
The machine is shared: read the load average printed beside each row.

`--get-each-trial` drives the page as it was before issue 24 instead: a GET .../trial
before every answer (the answer's reply not read), two requests per answer.

`--studies 1 20`: a row per number of studies. With more than one, the bench creates and
opens that many studies through the admin API, half of each kind. Each robot study gets one
participant, who sends its page's requests up to its first live session (the study,
registration, its state) and then holds its place to the end of the run, as a person would
while training over the live socket (whose load is bench_live's: a worker ticks tens of
sessions, not hundreds). Beside them, C participants are spread over the dog studies in
turn, each by its study's `/s/{slug}/` page's requests (`/api/studies/{slug}`,
`/api/studies/{slug}/participants`), going the whole way as above. So as many participants
answer as in the single study's row (C), and answers/s compare with it directly: the robot
participants are extra clients, not ones taken from the answering C (at C = 100, ten idle
robot participants among the hundred would leave 90 to answer, and a server the bench does
not saturate then takes a tenth fewer answers for that alone).

`--before REV`: one more row, first in each round, the default dog study by its old URLs on the
server as it was at git revision REV (checked out into a temporary worktree and run from there
with this checkout's virtual environment): the product's figure before a change, in the same
run. For issue 26, "today's single-study figure" is the server before studies existed:
`--before 5754239` (main just before the studies were merged).

`--side-by-side`: a round's rows run at the same time, each server driven by its own client
process, so that whatever else slows the shared machine slows them alike; the servers share its
two cores, so each row's absolute figures are about half a row's alone (no baseline row is run),
and their ratio in a round is the per-request cost compared (the summary's "median of each
round's x").

`--repeats N`: each row N times, the rows of one concurrency interleaved (1, 20, 1, 20, ...), then
the median answers/s and CPU per request of each row: on a shared virtual machine the same run
differs by a tenth or more from one minute to the next, as much as the rows differ.

    .venv/bin/python tests/bench/bench_load.py [--seconds 8] [--concurrency 10 100 500]
        [--configs sqlite:1 postgresql:1 postgresql:2] [--get-each-trial] [--studies 1 20] [--before REV] [--side-by-side] [--repeats 1]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import multiprocessing
import os
import secrets
import statistics
import subprocess
import sys
import tempfile
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from pathlib import Path

import httpx
from sqlalchemy import create_engine, text

ROOT = Path(__file__).resolve().parents[2]
COACHLAB = str(Path(sys.executable).with_name("coachlab"))
PG = "postgresql+psycopg://postgres@127.0.0.1:5432"
ADMIN = "bench-admin-token-0123456789abcdef"
TIMEOUT_S = 10
KINDS = ("study", "register", "check", "trial", "answer", "questionnaire", "state", "post")
"""What each request is, for the tally: the page's requests, and the baseline's one POST."""


class Connection:
    """One keep-alive HTTP/1.1 connection: just enough client to measure the server, not itself."""

    def __init__(self, port: int, log: list[tuple[str, str]] | None = None):
        self.port = port
        self.reader = self.writer = None
        self.log = log
        """When a list: every request's (method, path) is appended to it."""

    async def request(self, method: str, path: str, body: dict | None = None, token: str | None = None) -> tuple[int, bytes]:
        if self.log is not None:
            self.log.append((method, path))
        if self.writer is None:
            self.reader, self.writer = await asyncio.open_connection("127.0.0.1", self.port)
        payload = json.dumps(body).encode() if body is not None else b""
        head = f"{method} {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: {len(payload)}\r\n"
        if body is not None:
            head += "Content-Type: application/json\r\n"
        if token:
            head += f"Authorization: Bearer {token}\r\n"
        self.writer.write(head.encode() + b"\r\n" + payload)
        try:
            headers = await asyncio.wait_for(self.reader.readuntil(b"\r\n\r\n"), TIMEOUT_S)
            status = int(headers[9:12])
            length = next(int(line[15:]) for line in headers.lower().split(b"\r\n") if line.startswith(b"content-length:"))
            data = await asyncio.wait_for(self.reader.readexactly(length), TIMEOUT_S)
        except BaseException:
            self.close()
            raise
        if b"connection: close" in headers.lower():
            self.close()
        return status, data

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()
        self.reader = self.writer = None


class Tally:
    def __init__(self):
        self.latency: dict[str, list[float]] = {kind: [] for kind in KINDS}
        self.errors: Counter = Counter()
        self.requests = 0

    async def timed(self, kind: str, call) -> tuple[int, bytes] | None:
        start = time.perf_counter()
        try:
            status, data = await call
        except (asyncio.TimeoutError, TimeoutError):
            self.errors[f"{kind} timeout"] += 1
            return None
        except (OSError, asyncio.IncompleteReadError) as exc:
            self.errors[f"{kind} {type(exc).__name__}"] += 1
            return None
        self.requests += 1
        if status >= 300:
            self.errors[f"{kind} HTTP {status}"] += 1
            return None
        self.latency[kind].append(time.perf_counter() - start)
        return status, data


def right_answers() -> dict[str, str]:
    """The default protocol's comprehension check, answered right (the page's participant passes it)."""
    from study.dog.texts import DEFAULT_COMPREHENSION

    return {q.id: q.correct for q in DEFAULT_COMPREHENSION.questions}


QUESTIONNAIRE = {"learning": 6, "change": "got better", "dog_owner": "yes", "strategy": "praise moves towards the goal"}
"""The default questionnaire's answers, as tests/static/pages.py fills them in on the page."""


async def participant_path(conn: Connection, tally: Tally, stop: float = float("inf"), get_each_trial: bool = False,
                           check: dict[str, str] | None = None, slug: str | None = None) -> bool:
    """One participant from the page's first request to its completion code, as static/dog/dog.js sends them
    (a direct link, no reload, every answer stored at once); True if they got there before `stop`.

    GET /api/study; POST /api/participants (with the page's own token); POST .../comprehension; GET .../trial;
    one POST .../responses per trial, whose reply carries the next trial (the prior's screen between the
    tutorial and training sends nothing); POST .../questionnaire; GET .../trial (the completion code).
    get_each_trial: the page before issue 24, which sent GET .../trial before every answer and read the
    answer's reply for nothing (and asked twice at the prior's screen).
    slug: the study's own page (/s/{slug}/) instead of the default study's (/study/)."""
    study, register = ((f"/api/studies/{slug}", f"/api/studies/{slug}/participants") if slug
                       else ("/api/study", "/api/participants"))
    if await tally.timed("study", conn.request("GET", study)) is None:
        return False
    token = secrets.token_urlsafe(32)  # as the page's newToken(): 32 random bytes
    reply = await tally.timed("register", conn.request("POST", register, {"platform": "direct"}, token=token))
    if reply is None:
        return False
    base = f"/api/participants/{json.loads(reply[1])['participant_id']}"
    body = {"attempt": 1, "answers": check if check is not None else right_answers()}
    if await tally.timed("check", conn.request("POST", f"{base}/comprehension", body, token=token)) is None:
        return False

    async def ask() -> dict | None:
        reply = await tally.timed("trial", conn.request("GET", f"{base}/trial", token=token))
        return json.loads(reply[1]) if reply else None

    trial = await ask()
    prior_shown = False
    while trial is not None and trial["phase"] in ("tutorial", "training"):
        if time.monotonic() >= stop:
            return False
        if get_each_trial and trial["phase"] == "training" and not prior_shown:
            trial = await ask()  # the old page asked again after the prior's screen
        prior_shown = prior_shown or trial["phase"] == "training"
        body = {"episode": trial["episode"], "step": trial["step"], "value": float(trial["index"] % 50),
                "touched": True, "client_ms": 1500.0}
        reply = await tally.timed("answer", conn.request("POST", f"{base}/responses", body, token=token))
        if reply is None:
            return False
        trial = await ask() if get_each_trial else json.loads(reply[1])["next"]
    if trial is None or trial["phase"] != "questionnaire":
        return False
    body = {"answers": QUESTIONNAIRE}
    if await tally.timed("questionnaire", conn.request("POST", f"{base}/questionnaire", body, token=token)) is None:
        return False
    done = await ask()
    return done is not None and done["phase"] == "done"


async def robot_participant_path(conn: Connection, tally: Tally, slug: str) -> bool:
    """A robot study's participant by its /s/{slug}/ page (static/robot_study/robot.js, direct link), up to
    its first live session: the study, registration with the page's token, then the participant's state."""
    if await tally.timed("study", conn.request("GET", f"/api/studies/{slug}")) is None:
        return False
    token = secrets.token_urlsafe(32)
    reply = await tally.timed("register", conn.request("POST", f"/api/studies/{slug}/participants",
                                                       {"platform": "direct"}, token=token))
    if reply is None:
        return False
    me = json.loads(reply[1])["participant_id"]
    return await tally.timed("state", conn.request("GET", f"/api/robot-study/participants/{me}", token=token)) is not None


async def participant(port: int, stop: float, tally: Tally, get_each_trial: bool = False,
                      study: tuple[str, str] | None = None) -> None:
    """Participants one after another on one connection until `stop`: a new one when one is done.
    study: (slug, kind) of the participants' study; None: the default dog study by its old URLs."""
    conn = Connection(port)
    if study is not None and study[1] == "robot":
        await robot_participant_path(conn, tally, study[0])
        conn.close()
        await asyncio.sleep(max(0.0, stop - time.monotonic()))  # training over the live socket from here on
        return
    check = right_answers()
    slug = study[0] if study else None
    while time.monotonic() < stop:
        if not await participant_path(conn, tally, stop, get_each_trial, check, slug) and time.monotonic() < stop:
            await asyncio.sleep(0.5)  # a refused or timed-out request: wait, then a new participant
    conn.close()


def open_studies(port: int, n: int) -> list[tuple[str, str]]:
    """n new studies, open, half of each kind (the admin API, as a researcher makes them): (slug, kind) each."""
    made = []
    with httpx.Client(base_url=f"http://127.0.0.1:{port}", headers={"Authorization": f"Bearer {ADMIN}"}, timeout=30) as c:
        for k in range(n):
            slug, kind = f"bench-{k:02d}", ("dog", "robot")[k % 2]
            c.post("/api/admin/studies", json={"slug": slug, "kind": kind, "title": f"Bench {k}"}).raise_for_status()
            c.patch(f"/api/admin/studies/{slug}", json={"status": "open"}).raise_for_status()
            made.append((slug, kind))
    return made


async def baseline_client(port: int, stop: float, tally: Tally) -> None:
    conn = Connection(port)
    while time.monotonic() < stop:
        await tally.timed("post", conn.request("POST", "/rows", {"value": 1.0}))
    conn.close()


def drive(client, port: int, concurrency: int, seconds: float, studies: list | None = None,
          **options) -> tuple[Tally, float]:
    """`concurrency` clients until `seconds` have passed; with `studies`, those over the dog studies in
    turn and, beside them, one client in each robot study."""
    async def run() -> tuple[Tally, float]:
        tally = Tally()
        start = time.monotonic()
        spread = [{}] * concurrency
        if studies:
            robots = [s for s in studies if s[1] == "robot"]
            dogs = [s for s in studies if s[1] == "dog"]
            spread = [{"study": s} for s in robots] + [{"study": dogs[k % len(dogs)]} for k in range(concurrency)]
        await asyncio.gather(*(client(port, start + seconds, tally, **options, **where) for where in spread))
        return tally, time.monotonic() - start
    return asyncio.run(run())


@contextmanager
def database(backend: str, folder: Path, name: str):
    if backend == "sqlite":
        yield f"sqlite:///{folder / name}.db"
        return
    db = f"bench_{name}_{os.getpid()}"
    admin = create_engine(f"{PG}/test", isolation_level="AUTOCOMMIT")
    with admin.connect() as c:
        c.execute(text(f'DROP DATABASE IF EXISTS "{db}" WITH (FORCE)'))
        c.execute(text(f'CREATE DATABASE "{db}"'))
    try:
        yield f"{PG}/{db}"
    finally:
        with admin.connect() as c:
            c.execute(text(f'DROP DATABASE IF EXISTS "{db}" WITH (FORCE)'))
        admin.dispose()


@contextmanager
def server(argv: list[str], port: int, ready: str, code: Path = ROOT):
    """A server process run from `code` (this checkout, or a worktree of --before's revision)."""
    env = {**os.environ, "COACHLAB_ADMIN_TOKEN": ADMIN, "PYTHONPATH": str(code)}
    proc = subprocess.Popen(argv, cwd=code, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120  # a busy shared machine starts servers slowly
        while True:
            try:
                method, path = ready.split()
                status = httpx.request(method, f"http://127.0.0.1:{port}{path}",
                                       json={"value": 0.0} if method == "POST" else None, timeout=2).status_code
                if status < 500:
                    break
            except httpx.TransportError:
                pass
            if time.monotonic() > deadline or proc.poll() is not None:
                raise RuntimeError(f"{argv} did not come up")
            time.sleep(0.2)
        yield proc
    finally:
        proc.terminate()
        proc.wait(timeout=30)


@contextmanager
def checkout(rev: str | None, folder: Path):
    """The code of git revision `rev` in a temporary worktree (None: this checkout)."""
    if rev is None:
        yield ROOT
        return
    tree = folder / "before"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "--quiet", str(tree), rev], check=True)
    try:
        yield tree
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], check=True)


def cpu_seconds(pid: int) -> float:
    """CPU time (user + system) of a process and its children (uvicorn's workers), from /proc."""
    tick = os.sysconf("SC_CLK_TCK")
    total = 0.0
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rpartition(")")[2].split()
        except OSError:
            continue
        if int(stat.parent.name) == pid or int(fields[1]) == pid:  # fields[1]: the parent's pid
            total += (int(fields[11]) + int(fields[12])) / tick
    return total


def free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def pct(values: list[float], q: float) -> str:
    if not values:
        return "-"
    values = sorted(values)
    return f"{values[min(len(values) - 1, int(q * len(values)))] * 1000:.0f}"


def load() -> str:
    return Path("/proc/loadavg").read_text().split()[0]


SERVE_FROM_CODE = "import sys; from server.cli import main; sys.exit(main(sys.argv[1:]))"
"""`coachlab` of the code on PYTHONPATH (the installed script would import it too, but says so less plainly)."""


def study_server(stack: ExitStack, backend: str, workers: str, folder: Path, name: str, code: Path,
                 n_studies: int) -> tuple[int, int, list | None]:
    """A row's server, run from `code` on a database of its own, up, with its studies open: (port, pid,
    studies). The context is `stack`'s."""
    url = stack.enter_context(database(backend, folder, name))
    port = free_port()
    argv = ([COACHLAB] if code == ROOT else [sys.executable, "-c", SERVE_FROM_CODE]) + [
        "serve", "--port", str(port), "--database-url", url, "--workers", workers]
    proc = stack.enter_context(server(argv, port, "GET /healthz", code))
    return port, proc.pid, open_studies(port, n_studies) if n_studies > 1 else None


@dataclass
class Row:
    """One row's run: what the server did for its participants, and the bare baseline's rate (None side by side)."""

    label: str
    study: Tally
    seconds: float
    cpu: float
    base_rate: float | None
    load_before: str

    @property
    def answers(self) -> float:
        return len(self.study.latency["answer"]) / self.seconds

    @property
    def cpu_ms(self) -> float:
        return 1000 * self.cpu / max(self.study.requests, 1)

    def line(self, config: str, c: int) -> str:
        backend, workers = config.split(":")
        errors = ", ".join(f"{n} {k}" for k, n in sorted(self.study.errors.items())) or "0"
        base = f"{self.base_rate:.0f} | {self.answers / self.base_rate:.2f}" if self.base_rate else "- | -"
        latency = self.study.latency
        return (f"| {backend}, {workers} worker{'s' if workers != '1' else ''} | {self.label} | {c} | "
                f"{self.study.requests / self.seconds:.0f} | {self.answers:.0f} | {base} | "
                f"{pct(latency['answer'], 0.5)} / {pct(latency['answer'], 0.99)} | "
                f"{pct(latency['register'], 0.5)} / {pct(latency['register'], 0.99)} | "
                f"{self.cpu_ms:.2f} ms | {errors} | {self.load_before}-{load()} |")


def side_by_side_round(rows, backend: str, workers: str, c: int, run: int, folder: Path, args) -> list[Row]:
    """Every row's server at once, each driven by a client process of its own."""
    before = load()
    with ExitStack() as stack:
        up = [study_server(stack, backend, workers, folder, f"study{c}_{n}_{run}_{k}", code, n)
              for k, (_, code, n) in enumerate(rows)]
        with ProcessPoolExecutor(len(rows), mp_context=multiprocessing.get_context("fork")) as pool:
            cpu = [cpu_seconds(pid) for _, pid, _ in up]
            driven = [pool.submit(drive, participant, port, c, args.seconds, studies,
                                  get_each_trial=args.get_each_trial) for port, _, studies in up]
            driven = [d.result() for d in driven]
            cpu = [cpu_seconds(pid) - t for (_, pid, _), t in zip(up, cpu)]
    return [Row(label, study, seconds, used, None, before)
            for (label, _, _), (study, seconds), used in zip(rows, driven, cpu)]


def one_at_a_time_round(rows, backend: str, workers: str, c: int, run: int, folder: Path, args) -> list[Row]:
    """Each row in turn, after the bare FastAPI baseline on a database of its own."""
    done = []
    for k, (label, code, n_studies) in enumerate(rows):
        before = load()
        with database(backend, folder, f"base{c}_{run}_{k}") as url:
            port = free_port()
            argv = [sys.executable, "tests/bench/baseline_app.py", "--port", str(port), "--database-url", url,
                    "--workers", workers]
            with server(argv, port, "POST /rows"):
                base, base_s = drive(baseline_client, port, c, args.seconds)
        with ExitStack() as stack:
            port, pid, studies = study_server(stack, backend, workers, folder, f"study{c}_{run}_{k}", code, n_studies)
            cpu = cpu_seconds(pid)
            study, seconds = drive(participant, port, c, args.seconds, studies, get_each_trial=args.get_each_trial)
            cpu = cpu_seconds(pid) - cpu
        done.append(Row(label, study, seconds, cpu, len(base.latency["post"]) / base_s, before))
    return done


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=8.0, help="driving time per run (default 8)")
    parser.add_argument("--concurrency", type=int, nargs="+", default=[10, 100, 500])
    parser.add_argument("--configs", nargs="+", default=["sqlite:1", "postgresql:1", "postgresql:2"],
                        help="backend:workers pairs (default sqlite:1 postgresql:1 postgresql:2)")
    parser.add_argument("--get-each-trial", action="store_true",
                        help="the page before issue 24: GET .../trial before every answer")
    parser.add_argument("--studies", type=int, nargs="+", default=[1],
                        help="a row per number of open studies (default 1: the default dog study by its old URLs)")
    parser.add_argument("--before", metavar="REV",
                        help="add a first row: the default dog study on the server as it was at this git revision")
    parser.add_argument("--repeats", type=int, default=1,
                        help="run each row this many times, interleaved, and print the medians (default 1)")
    parser.add_argument("--side-by-side", action="store_true",
                        help="run a round's rows at once, each server with its own client process (no baseline)")
    args = parser.parse_args()
    if min(args.studies) < 1:
        parser.error("--studies must be at least 1")
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")
    runs: dict[tuple, list[Row]] = {}
    print("| config | studies | C | requests/s | answers/s | baseline POST/s | x baseline | answer p50 / p99 ms | "
          "registration p50 / p99 ms | server CPU per request | errors | load avg |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    round_of = side_by_side_round if args.side_by_side else one_at_a_time_round
    with tempfile.TemporaryDirectory() as tmp, checkout(args.before, Path(tmp)) as before_code:
        rows = ([(f"1 (at {args.before})", before_code, 1)] if args.before else []) + [
            (str(n), ROOT, n) for n in args.studies]
        """(label, the code its server runs, number of studies) per row of a round."""
        for config in args.configs:
            backend, workers = config.split(":")
            for c, run in [(c, r) for c in args.concurrency for r in range(args.repeats)]:
                for row in round_of(rows, backend, workers, c, run, Path(tmp), args):
                    print(row.line(config, c), flush=True)
                    runs.setdefault((config, c, row.label), []).append(row)
    if args.repeats > 1:
        print("\n| config | C | studies | runs | median answers/s | x the first row's | median of each round's x | "
              "median CPU per request |")
        print("|---|---|---|---|---|---|---|---|")
        for (config, c, label), done in runs.items():
            firsts = next(d for (f, k, _), d in runs.items() if (f, k) == (config, c))
            first = statistics.median(r.answers for r in firsts)
            answers = statistics.median(r.answers for r in done)
            paired = statistics.median(r.answers / f.answers for r, f in zip(done, firsts))  # a round's rows side by side
            print(f"| {config} | {c} | {label} | {len(done)} | {answers:.0f} | {answers / first:.2f} | {paired:.2f} | "
                  f"{statistics.median(r.cpu_ms for r in done):.2f} ms |")


if __name__ == "__main__":
    main()
