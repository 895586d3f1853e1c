"""`coachlab robot live` drives a real live session with the scripted trainer; `robot evaluate` scores it."""

import json

import pytest

from server.cli import main
from tests.conftest import free_port


@pytest.mark.slow
def test_robot_live_trains_over_the_socket_and_evaluate_scores_the_session(live_server, capsys):
    assert main(["robot", "live", "--url", live_server.url, "--behavior", "follow", "--seconds", "8",
                 "--seed", "4", "--format", "json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["frames"] > 100 and 6 <= r["sim_seconds"] <= 9
    assert sum(r["sent"].values()) >= 3 and r["acked"] == r["sent"] and r["errors"] == []
    url = live_server.settings.database_url
    assert main(["robot", "evaluate", r["session_id"], "--behavior", "follow", "--episodes", "2",
                 "--database-url", url, "--format", "json"]) == 0
    score = json.loads(capsys.readouterr().out)
    assert score["seed"] == 4 and score["step"] >= 150 and len(score["episodes"]) == 2
    assert score["feedback"] == {k: r["acked"].get(k, 0) for k in ("+1", "+4", "-1")}
    assert main(["replay", r["session_id"], "--database-url", url]) == 0


def test_robot_live_and_evaluate_refuse_bad_input(live_server, capsys):
    url = live_server.settings.database_url
    for argv, reason in (
            (["evaluate", "0123456789abcdef", "--behavior", "hide", "--database-url", url], "unknown live session"),
            (["evaluate", "x", "--behavior", "hide", "--database-url", "sqlite:////nonexistent/x.db"], "no database at"),
            (["live", "--url", f"http://127.0.0.1:{free_port()}", "--behavior", "hide", "--seconds", "1"], "live session at"),
            (["live", "--url", live_server.url, "--behavior", "hide", "--session", "abc"], "--session needs"),
            (["live", "--url", live_server.url, "--behavior", "hide", "--session", "0123456789abcdef", "--token", "t",
              "--seconds", "1"], "4404")):
        assert main(["robot", *argv]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and reason in err, err
