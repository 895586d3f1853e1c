"""`coachlab power`: the documented JSON and files, a pilot fitted before simulating, exit 2 on bad input."""

import json

import pytest

from server.cli import main
from study.dog.trainers import model_for
from tests.factories import synthetic_export


def test_json_table_and_files(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["power", "--reps", "200", "--participants", "12,30", "--format", "json", "--out", str(out),
                 "--no-progress"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data == json.loads((out / "power.json").read_text())
    assert [s["participants"] for s in data["sizes"]] == [12, 30]
    for size in data["sizes"]:
        assert {"participants", "kruskal_wallis", "wilcoxon", "pairwise"} <= set(size)
        assert set(size["wilcoxon"]) == {"improving", "steady", "degrading"}
        assert set(size["pairwise"]) == {"improving-steady", "improving-degrading", "steady-degrading"}
        shares = [size["kruskal_wallis"], *size["wilcoxon"].values(), *size["pairwise"].values()]
        assert all(0.0 <= s <= 1.0 for s in shares)
    assert data["n_for_80"] in (12, 30, None) and data["n_for_90"] in (12, 30, None)
    assert data["sizes"][1]["kruskal_wallis"] >= 0.8 and data["n_for_80"] == (
        12 if data["sizes"][0]["kruskal_wallis"] >= 0.8 else 30)
    assert (out / "power.png").read_bytes().startswith(b"\x89PNG") and (out / "power.svg").exists()


def test_markdown_names_the_sample_size_for_80_and_90_percent(capsys):
    assert main(["power", "--reps", "100", "--participants", "6", "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "| N | per condition | Kruskal-Wallis |" in text and "| 6 | 2/2/2 |" in text
    assert "80 % power for the Kruskal-Wallis test: " in text


@pytest.mark.slow
def test_a_pilot_is_fitted_and_printed(tmp_path, capsys):
    folder = synthetic_export(tmp_path / "pilot", kind="policy-dependent", participants=30, seed=5)
    assert main(["power", "--pilot", str(folder), "--reps", "100", "--participants", "30", "--format", "json",
                 "--no-progress"]) == 0
    pilot = json.loads(capsys.readouterr().out)["pilot"]
    truth = model_for("policy-dependent")
    assert pilot["participants"] >= 25
    assert pilot["noise_sd"] == pytest.approx(truth.noise_sd, rel=0.3)
    assert pilot["improvement_weight"] / pilot["task_weight"] == pytest.approx(
        truth.improvement_weight / truth.task_weight, abs=0.2)
    assert pilot["zero_rate"] == pytest.approx(truth.zero_rate, abs=0.05)
    assert pilot["snapper_share"] == pytest.approx(truth.snapper_share, abs=0.3)
    assert main(["power", "--pilot", str(folder), "--reps", "50", "--participants", "30", "--no-progress"]) == 0
    assert capsys.readouterr().out.startswith("# Simulated participants fitted to the pilot")


@pytest.mark.parametrize("argv, message", [
    (["--participants", "2"], "at least one participant per condition"),
    (["--participants", "30,x"], "expected whole numbers separated by commas"),
    (["--reps", "0"], "--reps"),
    (["--alpha", "0.7"], "--alpha"),
    (["--pilot", "/nonexistent"], "--pilot /nonexistent"),
    (["--protocol", "/nonexistent.json"], "cannot read protocol"),
])
def test_bad_input_exits_2_with_one_line(argv, message, capsys):
    assert main(["power", "--reps", "10", "--no-progress", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err
