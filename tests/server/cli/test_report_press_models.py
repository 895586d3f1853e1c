"""`coachlab report --study robot --models` and `--study live`: simulated trainers whose presses follow
the advantage or the quality, through a stored, exported and replayed log, are found to do so."""

from __future__ import annotations

import csv
import json

import pytest

from server.cli import main
from study.robot.press_judging import ModelTrainerConfig
from tests.factories import synthetic_robot_export

PEOPLE = [("adv", "coach", 1, ModelTrainerConfig("advantage")),
          ("qual", "coach", 2, ModelTrainerConfig("quality")),
          ("greedy", "tamer", 3, ModelTrainerConfig("quality"))]


@pytest.fixture(scope="module")
def export(tmp_path_factory):
    return synthetic_robot_export(tmp_path_factory.mktemp("robot-export"), PEOPLE, seconds=30.0, test_episodes=1)


@pytest.mark.slow
def test_each_trainer_is_explained_by_the_reading_its_presses_follow(export, tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["report", "--study", "robot", "--csv", str(export / "robot_participants.csv"), "--cohort",
                 "synthetic", "--models", "--format", "json", "--out", str(out)]) == 0
    models = json.loads(capsys.readouterr().out)["models"]
    best = {p["participant_id"]: p for p in models["per_participant"]}
    assert best["adv"]["best"] == "advantage" and best["adv"]["evidence_advantage"] > 2
    assert best["qual"]["best"] == "quality" and best["qual"]["evidence_advantage"] < -2
    # a greedy robot's own action has no advantage: the quality against the floor, and no part in the pooled test
    assert best["greedy"]["best"] == "quality"
    assert best["greedy"]["aic"]["advantage"] == pytest.approx(best["greedy"]["aic"]["constant"] + 2, abs=0.5)
    assert models["pooled_lrt"]["participants"] == 2 and models["left_out"] == {}
    assert all(p["presses"] >= 10 for p in models["per_participant"])
    for name in ("report.md", "report.html", "robot_training.png", "press_models.png", "press_models.svg"):
        assert (out / name).stat().st_size > 0
    assert "Does a press follow the action's quality (TAMER) or its advantage (COACH)?" in (out / "report.md").read_text()


@pytest.mark.slow
def test_a_live_session_from_the_database_and_a_log_that_does_not_replay(export, tmp_path, capsys):
    sessions = list(csv.DictReader((export / "live_sessions.csv").open()))
    first = sessions[0]["session_id"]
    assert main(["report", "--study", "live", "--database-url", f"sqlite:///{export / 'live.db'}", "--behavior",
                 "follow", "--session", first, "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["study"] == "live" and [p["participant_id"] for p in data["models"]["per_participant"]] == [first]
    assert data["models"]["per_participant"][0]["best"] == "advantage"
    # the same session with one logged probability changed: left out, and why
    rows = list(csv.DictReader((export / "live_events.csv").open()))
    press = next(r for r in rows if r["session_id"] == first and r["probs"])
    probs = json.loads(press["probs"])
    probs[0] += 0.01
    press["probs"] = json.dumps(probs)
    bad = tmp_path / "bad"
    bad.mkdir()
    with (bad / "live_events.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (bad / "live_sessions.csv").write_text((export / "live_sessions.csv").read_text())
    assert main(["report", "--study", "live", "--csv", str(bad / "live_sessions.csv"), "--behavior", "follow",
                 "--session", first]) == 0
    text = capsys.readouterr().out
    assert (f"Participant {first} is left out: the replay of session {first} gives other probabilities than its "
            f"log at step {press['step']}.") in text


def _live_files(folder):
    (folder / "live_sessions.csv").write_text("session_id,algorithm,seed,step,agent_config,robot_config,limit_step\n"
                                              "s1,coach,1,0,{},{},\n")
    (folder / "live_events.csv").write_text("session_id,seq,step,kind,value,x,y,mode,credited_step,probs\n")
    return folder / "live_sessions.csv"


@pytest.mark.parametrize("extra, reason", [
    ([], "the following arguments are required: --behavior (`coachlab report live --help` lists the options)"),
    (["--behavior", "dance"], "--behavior 'dance': not a behaviour; known: push-pull, hide, follow, alternate, cylinder"),
    (["--behavior", "follow", "--session", "nope"], "--session nope: no such session in the export"),
    (["--behavior", "follow", "--models-bootstrap", "5"], "unrecognized arguments: --models-bootstrap 5 (`coachlab report live --help` lists the options)"),
])
def test_bad_input_for_the_live_press_models_exits_2_with_one_line(tmp_path, capsys, extra, reason):
    assert main(["report", "--study", "live", "--csv", str(_live_files(tmp_path)), *extra]) == 2
    assert capsys.readouterr().err == f"coachlab: error: {reason}\n"


def test_the_robot_report_asks_for_the_live_files_it_replays(tmp_path, capsys):
    from server.robot_study.export import PARTICIPANT_COLUMNS
    from tests.analysis.robot_study.test_report import rows
    from tests.server.cli.test_robot_report import write

    table = write(tmp_path / "robot_participants.csv", rows(), PARTICIPANT_COLUMNS)
    assert main(["report", "--study", "robot", "--csv", str(table), "--models"]) == 2
    assert capsys.readouterr().err == ("coachlab: error: --models needs live_sessions.csv and live_events.csv beside "
                                       "robot_participants.csv (`coachlab export` writes them)\n")
    assert main(["report", "--csv", str(table), "--session", "s1"]) == 2
    assert capsys.readouterr().err == "coachlab: error: unrecognized arguments: --session s1 (`coachlab report dog --help` lists the options)\n"
