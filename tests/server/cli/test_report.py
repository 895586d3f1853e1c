"""`coachlab report --csv`: tables on stdout, files in --out, exit 2 with one line on bad input."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from server.cli import main
from tests.analysis.conftest import SEED_STUDY

VALUES = {  # data set A of tests/analysis/test_stats.py (R-checked there)
    "improving": [24, 30, -10, 0, 50, 25, 24, -25, 10, 0, 35, 24, -5, 40, 15],
    "steady": [-23.5, -30, 0, -25, -50, 10, -25, -10, -40, -25, 5, -15, 0, -35],
    "degrading": [-18, -20, 0, -25, 15, -18, -30, -5, 0, -10, -40, 20, -18],
}
COLUMNS = ["participant_id", "platform", "condition", "prior_label", "phase", "episode", "step", "value"]


def _write(path: Path, values=VALUES, columns=COLUMNS, tweak=None) -> Path:
    rows = []
    for condition, vals in values.items():
        for i, v in enumerate(vals):
            base = {"participant_id": f"{condition}-{i}", "platform": "direct", "condition": condition,
                    "prior_label": "x", "phase": "training", "episode": 3}
            rows += [{**base, "step": 0, "value": v}, {**base, "step": 1, "value": 5}]
    if tweak:
        tweak(rows)
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    return path


def test_report_prints_tables_and_writes_every_file(tmp_path, capsys):
    csv_path = _write(tmp_path / "responses.csv")
    out = tmp_path / "out"
    assert main(["report", "--csv", str(csv_path), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "| improving | 15 | 15.80 | 24.00 |" in printed
    assert "There was a main effect across the three conditions (H(2) = 16.02, p < .001" in printed
    assert sorted(p.name for p in out.iterdir()) == [
        "feedback_first_step.png", "feedback_first_step.svg", "report.html", "report.json", "report.md"]
    assert (out / "report.md").read_text() == printed
    assert (out / "feedback_first_step.png").read_bytes().startswith(b"\x89PNG")
    html = (out / "report.html").read_text()
    assert "data:image/png;base64," in html and "<table>" in html

    assert main(["report", "--csv", str(csv_path), "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data == json.loads((out / "report.json").read_text())
    assert data["kruskal_wallis"]["statistic"] == pytest.approx(16.01930731940919, rel=1e-12)  # R, kruskal.test


def test_measure_participants_and_alternative_flags(tmp_path, capsys):
    def steady_step1_is_6(rows):
        for row in rows:
            if row["condition"] == "steady" and row["step"] == 1:
                row["value"] = 6

    csv_path = _write(tmp_path / "responses.csv", tweak=steady_step1_is_6)
    people = tmp_path / "participants.csv"
    people.write_text("participant_id,status\n" + "".join(
        f"{c}-{i},{'abandoned' if i == 0 else 'completed'}\n" for c, v in VALUES.items() for i in range(len(v))))
    args = ["report", "--csv", str(csv_path), "--participants", str(people), "--format", "json",
            "--episode", "3", "--step", "1", "--alternative", "steady=greater"]
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["measure"]["step"] == 1
    assert data["participants"] == {"status": "completed", "excluded": 3, "n": 39, "cohort": None, "left_out": {}}
    assert data["conditions"]["steady"]["mean"] == 6 and data["conditions"]["improving"]["mean"] == 5
    assert data["conditions"]["steady"]["wilcoxon"]["alternative"] == "greater"
    assert main(args + ["--all-participants"]) == 0
    assert json.loads(capsys.readouterr().out)["participants"]["n"] == 42


def _drop_value_column(path):
    return _write(path, columns=[c for c in COLUMNS if c != "value"])


def _out_of_range(path):
    return _write(path, tweak=lambda rows: rows[4].__setitem__("value", 75))


def _no_degrading(path):
    path.with_name("study.json").write_text(json.dumps(SEED_STUDY))  # the export says which conditions there are
    return _write(path, values={**VALUES, "degrading": []})


@pytest.mark.parametrize("make, reason", [
    (_drop_value_column, "responses.csv: missing column 'value'"),
    (_out_of_range, "responses.csv line 6: value 75 outside [-50, 50]"),
    (_no_degrading, "no participant in condition 'degrading' answered training episode 3 step 0"),
])
def test_malformed_csv_exits_2_with_one_line(tmp_path, capsys, make, reason):
    csv_path = make(tmp_path / "responses.csv")
    assert main(["report", "--csv", str(csv_path)]) == 2
    captured = capsys.readouterr()
    assert captured.err == f"coachlab: error: {reason}\n"
    assert captured.out == ""


def test_bad_flags_exit_2(tmp_path, capsys):
    csv_path = _write(tmp_path / "responses.csv")
    assert main(["report", "--csv", str(csv_path), "--alternative", "steady=sideways"]) == 2
    assert capsys.readouterr().err.startswith("coachlab: error: --alternative 'steady=sideways'")
    assert main(["report", "--csv", str(tmp_path / "missing.csv")]) == 2
    assert "missing.csv: no such file" in capsys.readouterr().err


@pytest.mark.slow
def test_the_console_script_exits_2(tmp_path):
    csv_path = _out_of_range(tmp_path / "responses.csv")
    script = Path(sys.executable).with_name("coachlab")
    done = subprocess.run([str(script), "report", "--csv", str(csv_path)], capture_output=True, text=True)
    assert done.returncode == 2
    assert done.stderr.splitlines() == ["coachlab: error: responses.csv line 6: value 75 outside [-50, 50]"]


def test_missing_database_file_exits_2_and_creates_nothing(tmp_path, capsys):
    missing = tmp_path / "sub" / "study.db"
    assert main(["report", "--database-url", f"sqlite:///{missing}"]) == 2
    assert capsys.readouterr().err == f"coachlab: error: no database at {missing}\n"
    assert not missing.parent.exists()
    assert main(["report", "--database-url", "not a url"]) == 2
    assert capsys.readouterr().err.startswith("coachlab: error: cannot read the database not a url: ")


def test_condition_of_zeros_is_reported_not_computable(tmp_path, capsys):
    csv_path = _write(tmp_path / "responses.csv", values={**VALUES, "steady": [0, 0, 0]})
    assert main(["report", "--csv", str(csv_path), "--format", "json"]) == 0
    steady = json.loads(capsys.readouterr().out)["conditions"]["steady"]
    assert steady["zeros"] == 3 and steady["wilcoxon"]["computable"] is False
    assert steady["wilcoxon"]["pvalue"] is None and steady["wilcoxon"]["z"] is None
