"""Every documented value of every option of every command, and a bad value for every option, through
`server.cli.main` as the console script calls it (in this process, with the case's own working directory,
environment, stdout and stderr: a subprocess per case spent a second importing the package, for
hundreds of cases); `coachlab serve`, which runs until stopped, in a subprocess of the real console script,
which `test_the_console_script_is_the_same_main` also runs. All marked slow, as every run of a command is.

(a) The values come from the argparse tree that `coachlab ... --help` prints (each option's `choices`); the
few options that document their values only in the help text (the cliff world's agents, strategies and
readings) take the library's list, and the test checks that the help names each. One real call per
value, with settings that keep it short (the robot table's, which cannot be: see ACCEPTED).
(b) Each option with a value is given a bad one: outside its choices, not a number, negative, a file or
folder that is not there (or cannot be written), a JSON object that is not one, a server that is not
there. The command must exit 2 with exactly one line on stderr, which names the option or the value:
never a traceback, never a usage block.

A command, option or value added to the CLI is picked up here by itself: a command without a cheap call
in CHEAP, or an option without a bad value, fails `test_every_command_and_option_is_covered`.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import signal
import subprocess
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import httpx
import pytest

from server.cli import build_parser, main
from study.robot.readings import READINGS
from tests.conftest import ADMIN_TOKEN, free_port

COACHLAB = str(Path(sys.executable).with_name("coachlab"))
TIMEOUT_S = 120  # a bad value that is taken for a good one shows as a run that does not end


# ---------- the CLI as argparse sees it ----------

def leaf_commands(parser: argparse.ArgumentParser, path: tuple[str, ...] = ()):
    """(("robot", "train"), its parser) for every command that runs (no subcommands of its own)."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        yield path, parser
        return
    for name, sub in subs[0].choices.items():
        yield from leaf_commands(sub, path + (name,))


def valued_actions(parser: argparse.ArgumentParser):
    """The options (and positionals) that take a value: flags like --no-progress have none to get wrong."""
    return [a for a in parser._actions if a.nargs != 0 and not isinstance(a, argparse._HelpAction)]


def name_of(action) -> str:
    return action.option_strings[-1] if action.option_strings else action.dest


COMMANDS = dict(leaf_commands(build_parser()))


def documented_in_help() -> dict[tuple[str, str], tuple[str, ...]]:
    """Options whose values are documented in their help text, not as argparse choices (the parser loads no
    numpy: CliffSettings checks them), with the library's list of values."""
    from study.agents.tamer import READINGS as TAMER_READINGS
    from study.cliff.trainers import ACTION_READINGS, STRATEGIES

    return {("cliff", "--tamer-reading"): tuple(TAMER_READINGS), ("cliff", "--action-reading"): tuple(ACTION_READINGS),
            ("cliff", "--strategies"): tuple(STRATEGIES),
            ("cliff", "--agents"): ("q", "tamer", "tamer-text", "tamer-regression", "coach", "coach-0.9")}


LISTS = {("cliff", "--agents"), ("cliff", "--strategies")}
"""Comma lists: one call with every documented name in it, as a user runs them (--agents coach-0.9 stands for
coach-<lambda>)."""


def documented_values(command: tuple[str, ...], action) -> tuple[str, ...]:
    if action.choices is not None:
        return tuple(action.choices)
    key = (" ".join(command), name_of(action))
    values = documented_in_help().get(key, ())
    return (",".join(values),) if key in LISTS and values else values


# ---------- cheap calls ----------
# Each command's call is a dict: option -> value (None for a flag, a list for a repeated option); "" holds the
# positionals. {tmp}, {port}, {url}, {dog}, {robot}, {session} and {token} are filled in per case (see Context).

CHEAP: dict[tuple[str, ...], dict] = {
    ("serve",): {"--port": "{port}", "--database-url": "sqlite:///{tmp}/serve.db"},
    ("backup",): {"--database-url": "{db}", "--out": "{tmp}/backup.db"},
    ("export",): {"--database-url": "{db}", "--out": "{tmp}/export"},
    ("report", "dog"): {"--csv": "{dog}/responses.csv"},
    ("report", "robot"): {"--csv": "{robot}/robot_participants.csv", "--cohort": "synthetic"},
    ("report", "live"): {"--csv": "{robot}/live_sessions.csv", "--behavior": "follow"},
    ("crowd",): {"--url": "{url}", "--participants": "1", "--no-progress": None},
    ("power",): {"--reps": "5", "--participants": "6", "--no-progress": None},
    ("cliff",): {"--runs": "1", "--episodes": "2", "--cap": "20", "--agents": "q", "--strategies": "task",
                 "--out": "{tmp}/cliff", "--workers": "1", "--no-progress": None},
    ("robot", "train"): {"--behavior": "follow", "--algorithm": "coach", "--seconds": "1", "--episodes": "1",
                         "--no-progress": None},
    ("robot", "unlearning"): {"--algorithm": "coach"},
    ("robot", "bench"): {"--steps": "10"},
    ("robot", "table"): {"--seeds": "1", "--seconds": "0.5", "--workers": "1", "--behavior": ["follow"],
                         "--algorithm": ["coach"], "--ablation": None},
    ("robot", "credit"): {"--seeds": "1", "--seconds": "1", "--behavior": ["follow"]},
    ("robot", "live"): {"--url": "{url}", "--behavior": "follow", "--seconds": "0.5", "--clock": "session"},
    ("robot", "evaluate"): {"": ["{session}"], "--behavior": "follow", "--episodes": "1", "--database-url": "{db}"},
    ("replay",): {"": ["{session}"], "--database-url": "{db}"},
    ("study", "list"): {},
    ("study", "show"): {"": ["dog"]},
    ("study", "create"): {"": ["pilot-1"], "--kind": "dog"},
    ("study", "open"): {"": ["dog"]},
    ("study", "pause"): {"": ["dog"]},
    ("study", "close"): {"": ["robot"]},
    ("study", "copy"): {"": ["dog", "dog-2"]},
    ("token", "create"): {"--study": "dog", "--label": "a collaborator"},
    ("token", "list"): {},
    ("token", "revoke"): {"": ["{token}"]},
}
"""A short real run of each command. robot table: --ablation, the table's training runs without the ceiling fit
and the unlearning scenario, which take a minute even for one seed (see ACCEPTED); its --format values run."""

DROP = "(left out)"
"""In BESIDE: the option is left out of the call."""

BESIDE: dict[tuple[str, str, str | None], dict] = {
    # a value that works only with others: (command, option, value or None for every value) -> what changes
    ("report dog", "--models-bootstrap", None): {"--models": None},
    ("report dog", "--protocol", None): {"--models": None, "--models-bootstrap": "0"},
    ("report dog", "--step", None): {"--episode": "3"},
    ("report dog", "--phase", None): {"--episode": "3"},
    ("report dog", "--phase", "tutorial"): {"--episode": "0"},
    ("report dog", "--status", None): {"--participants": "{dog}/participants.csv"},
    ("report robot", "--status", "active"): {"--cohort": "all"},
    **{(f"report {r}", "--database-url", None): {"--csv": DROP} for r in ("dog", "robot", "live")},
    ("crowd", "--study", "robot"): {"--budget-seconds": "5", "--practice-seconds": "1"},
    **{("crowd", "--trainer", t): {"--study": "robot", "--budget-seconds": "5", "--practice-seconds": "1"}
       for t in ("scripted", "quality", "advantage")},
    ("crowd", "--budget-seconds", None): {"--study": "robot", "--practice-seconds": "1"},
    ("crowd", "--practice-seconds", None): {"--study": "robot", "--budget-seconds": "5"},
    **{(c, "--without", None): {"--reading": "authors"} for c in ("robot train", "robot credit")},
    **{(c, "--without", p): {"--reading": "live"} for c in ("robot train", "robot credit", "robot table")
       for p in READINGS["live"]},
    ("robot table", "--with", None): {"--ablation": DROP},  # refused with --ablation
    ("robot table", "--without", None): {"--ablation": DROP, "--reading": "authors"},
    ("robot table", "--tamer-config", None): {"--algorithm": ["tamer"]},
    ("robot live", "--token", None): {"--session": "no-such-session"},
    ("robot live", "--session", None): {"--token": "no-such-token"},
}

ACCEPTED = {("robot", "table", o) for o in ("--behavior", "--algorithm", "--reading", "--with", "--without")}
"""Values a real call cannot try cheaply: one full robot table takes a minute (its ceiling fit and unlearning
scenario), and --ablation refuses --with and --without. These options are the ones train and credit have (the
same constants: test_every_command_and_option_is_covered checks), which run each value for real; for the table,
each value must pass the parser and every check the command makes before its runs, up to the reading's pieces:
the call also gives --robot-config a setting it does not have, refused last, after them."""
NOT_A_SETTING = '{"no_such_setting": 1}'


# ---------- bad values ----------

BAD: dict[tuple[str, str], tuple[str, ...]] = {
    # options whose bad values are not implied by their type, metavar or choices
    ("serve", "--host"): ("256.0.0.1",),
    ("serve", "--database-url"): ("nosuch://x", "sqlite:///{tmp}/a-file/x.db"),
    ("backup", "--database-url"): ("sqlite:///{tmp}/missing.db",),
    ("backup", "--out"): ("{tmp}/a-file/copy.db", "{tmp}/a-file"),
    ("export", "--database-url"): ("sqlite:///{tmp}/missing.db",),
    **{(f"report {r}", "--database-url"): ("sqlite:///{tmp}/missing.db",) for r in ("dog", "robot", "live")},
    ("report robot", "--behavior"): ("no-such-behaviour",),
    ("report live", "--behavior"): ("no-such-behaviour",),
    ("report live", "--session"): ("no-such-session",),
    ("report dog", "--alternative"): ("improving", "improving=sideways"),
    ("crowd", "--url"): ("ftp://127.0.0.1", "http://127.0.0.1:{port}"),
    ("power", "--participants"): ("x", "-6", "0"),
    ("cliff", "--agents"): ("no-such-agent", ","),
    ("cliff", "--strategies"): ("no-such-strategy",),
    ("cliff", "--tamer-reading"): ("no-such-reading",),
    ("cliff", "--action-reading"): ("no-such-reading",),
    ("robot live", "--url"): ("ftp://127.0.0.1", "http://127.0.0.1:{port}"),
    **{(c, "--cluster"): ("tcp://127.0.0.1:{port}",) for c in ("robot table", "cliff", "power")},
    ("robot live", "--session"): ("no-such-session",),
    ("robot live", "--token"): ("no-such-token",),
    ("robot evaluate", "session_id"): ("no-such-session",),
    ("robot evaluate", "--database-url"): ("sqlite:///{tmp}/missing.db",),
    ("replay", "session_id"): ("no-such-session",),
    ("replay", "--database-url"): ("sqlite:///{tmp}/missing.db",),
    ("study create", "slug"): ("Not URL-safe", "dog"),
    **{("study create" if c == "create" else "study copy", "--title"): ("x" * 201,) for c in ("create", "copy")},
    ("study create", "--exclude"): ("no-such-study",),
    **{(f"study {c}", "slug"): ("no-such-study",) for c in ("show", "open", "pause", "close", "copy")},
    ("study copy", "new"): ("dog", "Not URL-safe"),
    ("token create", "--study"): ("no-such-study", "dog,no-such-study"),
    ("token create", "--label"): ("x" * 201,),
    ("token revoke", "id"): ("no-such-token",),
    **{(f"study {c}", "--database-url"): ("nosuch://x",)
       for c in ("create", "list", "show", "open", "pause", "close", "copy")},
    **{(f"token {c}", "--database-url"): ("nosuch://x",) for c in ("create", "list", "revoke")},
    ("export", "--study"): ("no-such-study",),
    **{(f"report {r}", "--study"): ("no-such-study",) for r in ("dog", "robot")},
    ("crowd", "--study"): ("no-such-study",),
}


def bad_values(command: tuple[str, ...], action) -> tuple[str, ...]:
    name = name_of(action)
    if (" ".join(command), name) in BAD:
        return BAD[" ".join(command), name]
    if action.choices is not None:
        return ("no-such-choice",)
    if action.type in (int, float):
        return ("x", "-1")
    if name == "--out":
        return ("{tmp}/a-file/out",)  # {tmp}/a-file is a file: nothing can be written under it
    if action.metavar in ("FILE", "DIR"):
        return ("{tmp}/missing",)
    if action.metavar == "JSON":
        return ("{", NOT_A_SETTING)
    return ()


# ---------- running the console script ----------

@dataclass
class Context:
    """What the placeholders stand for in one case; fixtures made only when a case needs them."""

    request: pytest.FixtureRequest
    tmp: Path
    port: int = field(default_factory=free_port)

    def fill(self, text: str) -> str:
        for key, fixture, part in (("{url}", "cli_server", "url"), ("{db}", "cli_server", "database_url"),
                                   ("{session}", "live_session", None), ("{dog}", "dog_export", None),
                                   ("{robot}", "robot_export", None)):
            if key in text:
                made = self.request.getfixturevalue(fixture)
                text = text.replace(key, str(made[part] if part else made))
        if "{token}" in text:  # a collaborator token in this case's own database (the default one in its folder)
            code, out, err = coachlab(["token", "create", "--study", "dog", "--format", "json"], self.tmp)
            assert code == 0, err
            text = text.replace("{token}", json.loads(out)["id"])
        return text.replace("{tmp}", str(self.tmp)).replace("{port}", str(self.port))


def argv_of(command: tuple[str, ...], call: dict, ctx: Context) -> list[str]:
    argv = list(command)
    for option, value in call.items():
        if option == "":
            argv += [ctx.fill(v) for v in value]
        elif value is None:
            argv.append(option)
        else:
            for v in value if isinstance(value, list) else [value]:
                argv += [option, ctx.fill(v)]
    return argv


def call_for(command: tuple[str, ...], option: str, value: str) -> dict:
    """The command's cheap call with `option` set to `value` (and what that value needs beside it)."""
    call = dict(CHEAP[command])
    for key in ((" ".join(command), option, None), (" ".join(command), option, value)):
        for k, v in BESIDE.get(key, {}).items():
            if v is DROP:
                call.pop(k, None)
            else:
                call[k] = v
    if option == "session_id":
        call[""] = [value]
    else:
        action = next(a for a in COMMANDS[command]._actions if name_of(a) == option)
        call[option] = [value] if isinstance(action, argparse._AppendAction) else value
    return call


def environment(folder: Path) -> dict[str, str]:
    return {**os.environ, "COACHLAB_ADMIN_TOKEN": ADMIN_TOKEN, "COACHLAB_DATA_DIR": str(folder)}


def coachlab(argv: list[str], cwd: Path) -> tuple[int, str, str]:
    """Run the command as the console script does (`server.cli.main`), in `cwd` with environment(cwd), and give
    (exit code, stdout, stderr); `coachlab serve` runs the console script and is stopped (SIGTERM) once it answers."""
    if argv[0] == "serve":
        return served(argv, cwd)
    out, err = Stream(), Stream()
    saved_cwd, saved_env = os.getcwd(), dict(os.environ)
    try:
        os.chdir(cwd)
        os.environ.update(environment(cwd))
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(argv)
            except SystemExit as exc:  # as the interpreter turns it into an exit code
                code = exc.code if isinstance(exc.code, int) else 0 if exc.code is None else 1
                if isinstance(exc.code, str):
                    print(exc.code, file=sys.stderr)
            except BaseException:
                traceback.print_exc()
                code = 1
    finally:
        os.chdir(saved_cwd)
        os.environ.clear()
        os.environ.update(saved_env)
    return code, out.text(), err.text()


class Stream(io.TextIOWrapper):
    """A text stream with a binary buffer beneath, as sys.stdout has, read back as text."""

    def __init__(self) -> None:
        super().__init__(io.BytesIO(), encoding="utf-8", write_through=True)

    def text(self) -> str:
        self.flush()
        return self.buffer.getvalue().decode()


def served(argv: list[str], cwd: Path) -> tuple[int, str, str]:
    proc = subprocess.Popen([COACHLAB, *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=cwd,
                            env=environment(cwd))
    url = f"http://127.0.0.1:{argv[argv.index('--port') + 1]}/healthz"
    deadline = time.monotonic() + TIMEOUT_S
    while proc.poll() is None and time.monotonic() < deadline:
        try:
            if httpx.get(url, timeout=2).status_code == 200:
                break
        except (httpx.TransportError, httpx.InvalidURL):
            time.sleep(0.1)
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=30)
    return (0 if proc.returncode == -signal.SIGTERM else proc.returncode), out, err  # uvicorn re-raises SIGTERM


def ready(url: str, proc: subprocess.Popen) -> None:
    deadline = time.monotonic() + 60
    while True:
        assert proc.poll() is None, "coachlab serve exited"
        try:
            if httpx.get(f"{url}/healthz", timeout=2).status_code == 200:
                return
        except httpx.TransportError:
            pass
        assert time.monotonic() < deadline, "coachlab serve did not come up"
        time.sleep(0.1)


# ---------- fixtures ----------

@pytest.fixture(scope="session")
def cli_server(tmp_path_factory) -> dict[str, str]:
    """A real `coachlab serve` on SQLite, for the commands that talk to a server (crowd, robot live) or read its
    database (backup, export, robot evaluate, replay)."""
    folder = tmp_path_factory.mktemp("cli-server")
    port, database_url = free_port(), f"sqlite:///{folder}/study.db"
    proc = subprocess.Popen([COACHLAB, "serve", "--port", str(port), "--database-url", database_url], cwd=folder,
                            env=environment(folder), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}"
    try:
        ready(url, proc)
        yield {"url": url, "database_url": database_url, "folder": folder}
    finally:
        proc.terminate()
        proc.wait(timeout=30)


@pytest.fixture(scope="session")
def live_session(cli_server) -> str:
    """A live session trained half a simulated second by `coachlab robot live`, stored in the server's database."""
    code, out, err = coachlab(["robot", "live", "--url", cli_server["url"], "--behavior", "follow", "--seconds", "0.5",
                               "--clock", "session", "--format", "json"], cli_server["folder"])
    assert code == 0, err
    return json.loads(out)["session_id"]


@pytest.fixture(scope="session")
def dog_export(tmp_path_factory) -> Path:
    """A dog-study export with every cohort and both statuses in every condition."""
    import csv

    from tests.factories import synthetic_export

    folder = synthetic_export(tmp_path_factory.mktemp("dog-export"), participants=36, seed=3)
    cohorts, statuses = ("live", "pilot", "synthetic"), {}
    for name in ("participants.csv", "responses.csv"):
        with (folder / name).open(newline="") as f:
            rows = list(csv.DictReader(f))
        for row in rows:
            i = int(row["participant_id"][3:])  # "imp007": the 8th of its condition
            row["cohort"] = cohorts[i % 3]
            if "status" in row:
                row["status"] = "completed" if i < 6 else "active"
        with (folder / name).open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
    return folder


@pytest.fixture(scope="session")
def robot_export(tmp_path_factory) -> Path:
    """A robot-study export: robot_participants.csv, live_sessions.csv and live_events.csv (cohort synthetic)."""
    from study.robot.press_judging import ModelTrainerConfig
    from tests.factories import synthetic_robot_export

    people = [(f"p{i}", algorithm, i, ModelTrainerConfig(model)) for i, (algorithm, model) in
              enumerate([("coach", "advantage"), ("tamer", "quality"), ("coach", "quality"), ("tamer", "advantage")])]
    return synthetic_robot_export(tmp_path_factory.mktemp("robot-export"), people, seconds=10.0, test_episodes=1)


# ---------- the cases ----------

def good_cases():
    for command, parser in COMMANDS.items():
        for action in valued_actions(parser):
            for value in documented_values(command, action):
                yield pytest.param(command, name_of(action), value, id=f"{' '.join(command)} {name_of(action)}={value}")


def bad_cases():
    for command, parser in COMMANDS.items():
        for action in valued_actions(parser):
            for value in bad_values(command, action):
                yield pytest.param(command, name_of(action), value, id=f"{' '.join(command)} {name_of(action)}={value}")


def test_every_command_and_option_is_covered():
    assert set(CHEAP) == set(COMMANDS), "every command needs a cheap call in CHEAP"
    uncovered = [f"{' '.join(c)} {name_of(a)}" for c, p in COMMANDS.items() for a in valued_actions(p)
                 if not bad_values(c, a)]
    assert uncovered == [], "options without a bad value in BAD"
    for (command, option), values in documented_in_help().items():
        action = next(a for a in COMMANDS[tuple(command.split())]._actions if name_of(a) == option)
        helped = action.help.replace("coach-<lambda>", "coach-0.9")
        assert [v for v in values if v not in helped] == [], f"{command} {option}: the help leaves values out"
    for *command, option in ACCEPTED:  # the table's values are those train or credit run for real
        table = next(a for a in COMMANDS[tuple(command)]._actions if name_of(a) == option)
        others = [a for c in (("robot", "train"), ("robot", "credit")) for a in COMMANDS[c]._actions
                  if name_of(a) == option]
        assert others and all(tuple(a.choices) == tuple(table.choices) for a in others), option


ECHOED = {("power", "--trainer"), ("crowd", "--trainer"), ("robot", "train", "--behavior"),
          ("robot", "train", "--algorithm"), ("robot", "live", "--behavior"), ("robot", "evaluate", "--behavior"),
          ("report", "--phase")}
"""Options whose value the command's output names (e.g. power's title: "... policy-independent crowd")."""


def shown(command: tuple[str, ...], option: str, value: str, out: str) -> None:
    """What a user sees of the value chosen, where the output says it."""
    if (*command, option) in ECHOED:
        assert value in out, out[:2000]
    if option == "--format":
        if value == "json":
            json.loads(out)
        elif value == "html":
            assert out.lstrip().lower().startswith("<!doctype html")
        else:
            assert out.strip() and not out.lstrip().startswith(("{", "["))


@pytest.mark.slow
@pytest.mark.parametrize("command, option, value", list(good_cases()))
def test_every_documented_value_runs(command, option, value, request, tmp_path):
    ctx = Context(request, tmp_path)
    call = call_for(command, option, value)
    accepted = (*command, option) in ACCEPTED
    if accepted:
        call.pop("--ablation", None)
        call["--robot-config"] = NOT_A_SETTING
    argv = argv_of(command, call, ctx)
    code, out, err = coachlab(argv, tmp_path)
    assert "Traceback" not in err, err
    if accepted:
        assert code == 2 and err.startswith("coachlab: error: --robot-config: unknown setting 'no_such_setting'"), err
        return
    assert code == 0, f"{' '.join(argv)}\n{err[-3000:]}"
    if command == ("serve",):
        assert ("every participant is marked pilot" in out) == (value == "pilot")
    shown(command, option, value, out)


@pytest.mark.slow
@pytest.mark.parametrize("command, option, value", list(bad_cases()))
def test_a_bad_value_exits_2_with_one_line(command, option, value, request, tmp_path):
    (tmp_path / "a-file").write_text("a file, not a folder\n")
    ctx = Context(request, tmp_path)
    argv = argv_of(command, call_for(command, option, value), ctx)
    code, out, err = coachlab(argv, tmp_path)
    assert code == 2 and err.count("\n") == 1 and err.endswith("\n"), f"{' '.join(argv)} -> {code}\n{err[-3000:]}"
    line = err.strip()
    assert line.startswith("coachlab") and ": error: " in line, line
    said = (option.lstrip("-"), option.lstrip("-").replace("-", "_"), ctx.fill(value), "database", "session")
    assert any(word in line for word in said), line


@pytest.mark.slow
def test_the_console_script_is_the_same_main(tmp_path):
    """The installed `coachlab` is server.cli.main: a command and a bad value through it give what the cases above
    get in-process."""
    for argv in (["study", "list"], ["study", "show", "no-such-study"], ["power", "--participants", "x"]):
        run = subprocess.run([COACHLAB, *argv], capture_output=True, text=True, cwd=tmp_path, env=environment(tmp_path),
                             timeout=TIMEOUT_S)
        assert (run.returncode, run.stdout, run.stderr) == coachlab(argv, tmp_path), argv
