"""`coachlab cliff` end to end on a small configuration, and the experiment's guarantees."""

import csv
import json

import numpy as np
import pytest

from server.cli import main
from study.cliff.output import summarize, write_results
from study.cliff.run import run_cliff
from study.cliff.settings import CliffSettings, parse_agent

SMALL = ["--runs", "8", "--episodes", "20", "--seed", "0", "--no-progress", "--workers", "1"]


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("cliff")
    assert main(["cliff", *SMALL, "--out", str(out), "--format", "json"]) == 0
    return out


@pytest.mark.slow
def test_small_run_writes_all_outputs(small_run):
    names = {p.name for p in small_run.iterdir()}
    assert names == {"steps.csv", "summary.json", "settings.json", "figure.png", "figure.svg"}
    assert (small_run / "figure.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in (small_run / "figure.svg").read_bytes()[:2000]
    rows = list(csv.DictReader(open(small_run / "steps.csv")))
    assert list(rows[0]) == ["strategy", "agent", "run", "episode", "steps"]
    assert len(rows) == 3 * 4 * 8 * 20
    assert {r["agent"] for r in rows} == {"q", "tamer", "coach", "coach-0.9"}
    settings = json.loads((small_run / "settings.json").read_text())
    assert settings["runs"] == 8 and settings["tamer_reading"] == "regression"


@pytest.mark.slow
def test_small_run_shows_the_papers_q_learning_contrast(small_run):
    summary = json.loads((small_run / "summary.json").read_text())
    task_q, action_q = summary["task/q"], summary["action/q"]
    assert 9 <= task_q["median_last"] <= 13  # a few steps from the 9-step optimum
    assert task_q["fail_last_frac"] == 0.0
    assert action_q["median_last"] == 1000 and action_q["fail_last_frac"] == 1.0  # positive cycles
    assert summary["action/tamer"]["median_last"] <= 15  # TAMER learns from action feedback
    steps = summary["steps_simulated"]
    rows = list(csv.DictReader(open(small_run / "steps.csv")))
    assert steps == sum(int(r["steps"]) for r in rows)
    for key in ("median_first", "median_last", "median_last10", "mean_last10", "never_improved_frac", "fail_last_frac"):
        assert key in summary["improvement/coach"]
    assert summary["elapsed_s"] > 0


@pytest.mark.slow  # runs the pairs in two threads
def test_same_seed_same_bytes_and_workers_do_not_matter(tmp_path):
    settings = CliffSettings(runs=4, episodes=10, cap=200, agents=("q", "coach-0.9"), strategies=("task", "improvement"))
    a, b = run_cliff(settings), run_cliff(settings, workers=2)
    write_results(a, tmp_path / "a")
    write_results(b, tmp_path / "b")
    assert (tmp_path / "a" / "steps.csv").read_bytes() == (tmp_path / "b" / "steps.csv").read_bytes()
    c = run_cliff(CliffSettings(**{**settings.__dict__, "seed": 1}))
    assert any((a.steps[k] != c.steps[k]).any() for k in a.steps)
    # a pair's steps do not depend on what else runs beside it
    alone = run_cliff(CliffSettings(**{**settings.__dict__, "agents": ("coach-0.9",), "strategies": ("improvement",)}))
    np.testing.assert_array_equal(alone.steps["improvement/coach-0.9"], a.steps["improvement/coach-0.9"])


def test_summary_counts_failures():
    settings = CliffSettings(runs=3, episodes=10, cap=50, agents=("q",), strategies=("action",))
    result = run_cliff(settings)
    result.steps["action/q"][:] = 50
    result.steps["action/q"][0, 3] = 12
    s = summarize(result)["action/q"]
    assert s["never_improved_frac"] == pytest.approx(2 / 3) and s["fail_last_frac"] == 1.0
    assert s["median_last10"] == 50 and s["mean_last10"] == pytest.approx((29 * 50 + 12) / 30)


def test_agent_names():
    assert parse_agent("coach-0.9") == ("coach", {"lam": 0.9})
    assert parse_agent("coach") == ("coach", {"lam": 0.0})
    assert parse_agent("tamer-text") == ("tamer", {"reading": "text"})
    for bad in ("sarsa", "coach-2", "tamer-x", "q-1"):
        with pytest.raises(ValueError):
            parse_agent(bad)


def test_a_trace_decay_outside_0_1_says_so(tmp_path, capsys):
    assert main(["cliff", "--agents", "coach-1.5", "--out", str(tmp_path), "--no-progress"]) == 2
    assert capsys.readouterr().err == "coachlab: error: agent 'coach-1.5': lambda must be in [0, 1), not 1.5\n"
    with pytest.raises(ValueError, match=r"lambda must be in \[0, 1\), not 1$"):
        parse_agent("coach-1")


@pytest.mark.parametrize("argv", [["--agents", "q,sarsa"], ["--strategies", "demo"], ["--runs", "0"], ["--agents", ","],
                                  ["--agents", "q,q"], ["--q-epsilon", "2"], ["--workers", "0"]])
def test_bad_input_exits_2_with_one_line(argv, tmp_path, capsys):
    assert main(["cliff", *argv, "--out", str(tmp_path), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("coachlab: error:")


@pytest.mark.slow
def test_markdown_summary_on_stdout(tmp_path, capsys):
    argv = ["cliff", "--runs", "2", "--episodes", "3", "--cap", "30", "--agents", "q", "--strategies", "task",
            "--out", str(tmp_path), "--no-progress", "--workers", "1"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert out.startswith("| strategy/agent |") and "| task/q |" in out and "steps simulated" in out


def test_options_left_out_keep_the_settings_defaults_quoted_in_the_help():
    import argparse

    from server.cli import build_parser
    from server.cli.cliff import settings_from_args

    args = build_parser().parse_args(["cliff"])
    assert settings_from_args(args) == CliffSettings()
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    helps = {a.dest: a.help for a in sub.choices["cliff"]._actions}
    d = CliffSettings()
    for dest, default in [("runs", d.runs), ("episodes", d.episodes), ("cap", d.cap), ("seed", d.seed),
                          ("agents", ",".join(d.agents)), ("q_epsilon", f"{d.q_epsilon:g}")]:
        assert f"(default {default})" in helps[dest]
    assert f"{d.tamer_reading} R_H += a (f - R_H) (the authors' code, default)" in helps["tamer_reading"]
    assert f"{d.action_reading} (shortest safe path, default)" in helps["action_reading"]
    assert len(d.strategies) == 3 and "(default all three)" in helps["strategies"]
    given = build_parser().parse_args(["cliff", "--runs", "3", "--tamer-reading", "text", "--plus-reward"])
    assert settings_from_args(given) == CliffSettings(runs=3, tamer_reading="text", plus_reward=True)


@pytest.mark.parametrize("argv, reason", [
    (["--tamer-reading", "both"], "unknown TAMER reading 'both'; known: text, regression"),
    (["--action-reading", "vibes"], "unknown action-feedback reading 'vibes'; known: text, code"),
])
def test_unknown_readings_exit_2_naming_the_known_ones(argv, reason, tmp_path, capsys):
    assert main(["cliff", *argv, "--out", str(tmp_path), "--no-progress"]) == 2
    assert capsys.readouterr().err == f"coachlab: error: {reason}\n"


def test_building_the_parser_loads_no_numpy():
    import subprocess
    import sys

    code = ("import argparse, sys; import server.cli.cliff as c; "
            "c.register(argparse.ArgumentParser().add_subparsers()); print('numpy' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "False"
