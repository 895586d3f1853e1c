"""`coachlab report --study robot`: from an export's CSVs, files in --out, exit 2 with one line on bad input."""

from __future__ import annotations

import csv
import json

import pytest

from server.cli import main
from server.robot_study.export import CURVE_COLUMNS, PARTICIPANT_COLUMNS
from tests.analysis.robot_study.test_report import curves, rows


def write(path, data, columns):
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore", restval="")
        w.writeheader()
        w.writerows(data)
    return path


def test_the_report_comes_out_in_three_formats_with_its_figure(tmp_path, capsys):
    export = tmp_path / "export"
    export.mkdir()
    table = write(export / "robot_participants.csv", rows(), PARTICIPANT_COLUMNS)
    write(export / "robot_curves.csv", curves(), CURVE_COLUMNS)
    out = tmp_path / "report"
    assert main(["report", "--study", "robot", "--csv", str(table), "--format", "json", "--out", str(out)]) == 0
    shown = json.loads(capsys.readouterr().out)
    assert shown["algorithms"]["coach"]["n"] == 6 and shown["algorithms"]["coach"]["curve"][0]["t"] == 0.0
    for name in ("report.md", "report.json", "report.html", "robot_training.png", "robot_training.svg"):
        assert (out / name).stat().st_size > 0
    assert "COACH against TAMER" in (out / "report.md").read_text()
    assert (out / "robot_training.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("extra, reason", [
    (["--episode", "2"], "unrecognized arguments: --episode 2 (`coachlab report robot --help` lists the options)"),
    (["--alternative", "coach=less"], "unrecognized arguments: --alternative coach=less (`coachlab report robot --help` lists the options)"),
    (["--behavior", "hide"], "robot_participants.csv: no participant with a score taught 'hide'"),
    (["--alpha", "2"], "--alpha must be between 0 and 1, not 2"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, extra, reason):
    table = write(tmp_path / "robot_participants.csv", rows(), PARTICIPANT_COLUMNS)
    assert main(["report", "--study", "robot", "--csv", str(table), *extra]) == 2
    assert capsys.readouterr().err == f"coachlab: error: {reason}\n"


def test_the_dog_report_refuses_the_robot_flags_and_a_missing_file_is_named(tmp_path, capsys):
    assert main(["report", "--csv", str(tmp_path / "responses.csv"), "--curves", "x.csv"]) == 2
    assert capsys.readouterr().err == "coachlab: error: unrecognized arguments: --curves x.csv (`coachlab report dog --help` lists the options)\n"
    assert main(["report", "--study", "robot", "--csv", str(tmp_path / "nope.csv")]) == 2
    assert capsys.readouterr().err == f"coachlab: error: {tmp_path / 'nope.csv'}: no such file\n"
    assert main(["report", "--study", "robot", "--database-url", f"sqlite:///{tmp_path / 'none.db'}"]) == 2
    assert capsys.readouterr().err == f"coachlab: error: no database at {tmp_path / 'none.db'}\n"
