"""`coachlab study` as a researcher runs it: create, list, show, open, pause, close, copy; bad input exits 2."""

from __future__ import annotations

import json

import pytest

from server.cli import main


@pytest.fixture
def study(fresh_database_url, capsys):
    """Run `coachlab study ...` on a fresh database: (exit code, stdout, stderr)."""

    def run(*argv: str) -> tuple[int, str, str]:
        code = main(["study", "--database-url", fresh_database_url, *argv])
        out, err = capsys.readouterr()
        return code, out, err

    return run


def test_a_study_is_created_opened_paused_closed_and_listed(study, tmp_path):
    protocol = tmp_path / "pilot.json"
    protocol.write_text(json.dumps({"texts": {"title": "The pilot"}}))
    code, out, _ = study("create", "pilot", "--kind", "dog", "--protocol", str(protocol), "--title", "Pilot",
                         "--exclude", "robot,dog")
    assert code == 0 and "status:          draft" in out and "link:            /s/pilot/" in out
    for action, status in (("open", "open"), ("pause", "paused"), ("open", "open"), ("close", "closed")):
        code, out, _ = study(action, "pilot")
        assert code == 0 and f"status:          {status}" in out
    code, out, _ = study("list", "--format", "json")
    listed = {s["slug"]: s for s in json.loads(out)}
    assert sorted(listed) == ["dog", "pilot", "robot"]
    assert (listed["pilot"]["status"], listed["pilot"]["exclude_studies"]) == ("closed", ["dog", "robot"])
    assert listed["dog"]["exclude_studies"] == ["robot"] and listed["robot"]["status"] == "open"
    code, out, _ = study("show", "pilot", "--format", "json")
    shown = json.loads(out)
    assert shown["protocol"] == {"texts": {"title": "The pilot"}} and shown["opened_at"] and shown["closed_at"]
    code, out, _ = study("copy", "pilot", "pilot-2", "--format", "json")
    assert (json.loads(out)["status"], json.loads(out)["protocol"]) == ("draft", {"texts": {"title": "The pilot"}})
    code, out, _ = study("list")
    assert code == 0 and out.splitlines()[0].split()[:3] == ["slug", "kind", "status"] and "pilot-2" in out


@pytest.mark.parametrize("argv, reason", [
    (("create", "Not URL safe", "--kind", "dog"), "a study's slug is 1 to 64 lowercase letters"),
    (("create", "dog", "--kind", "dog"), "a study with this slug exists already"),
    (("create", "x", "--kind", "robot", "--exclude", "nowhere"), "exclude_studies names a study that does not exist"),
    (("create", "x", "--kind", "cat"), "invalid choice: 'cat'"),
    (("show", "nowhere"), "no study has this slug"),
    (("open", "nowhere"), "no study has this slug"),
    (("copy", "dog", "Bad"), "a study's slug is 1 to 64"),
])
def test_bad_input_is_exit_2_with_one_line_and_changes_nothing(study, argv, reason):
    _, before, _ = study("list", "--format", "json")
    code, out, err = study(*argv)
    assert code == 2 and out == "" and err.count("\n") == 1 and reason in err
    assert study("list", "--format", "json")[1] == before


def test_a_closed_study_cannot_be_opened_again_and_a_bad_protocol_names_its_path(study, tmp_path):
    study("create", "s", "--kind", "robot")
    study("close", "s")
    code, _, err = study("open", "s")
    assert code == 2 and "a closed study stays closed" in err
    assert json.loads(study("show", "s", "--format", "json")[1])["status"] == "closed"
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"budget_seconds": 2}))
    code, _, err = study("create", "r", "--kind", "robot", "--protocol", str(bad))
    assert code == 2 and "protocol.budget_seconds: Input should be greater than or equal to 5" in err
    code, _, err = study("create", "r", "--kind", "robot", "--protocol", str(tmp_path / "missing.json"))
    assert code == 2 and "cannot read protocol" in err


@pytest.mark.parametrize("argv, reason", [
    (("report", "dog", "--study", "nowhere"), "no study has this slug: nowhere"),
    (("report", "robot", "--study", "nowhere"), "no study has this slug: nowhere"),
    (("report", "robot", "--study", "dog"), "study dog is a dog study, not a robot study"),
    (("report", "dog", "--study", "robot"), "study robot is a robot study, not a dog study"),
    (("report", "dog", "--study", "dog"), "the study dog in "),
    (("export", "--study", "nowhere", "--out", "-"), "no study has this slug"),
])
def test_a_report_or_export_of_an_unknown_or_other_kinds_study_says_so_in_one_line(study, fresh_database_url, capsys,
                                                                                  argv, reason):
    study("list")  # the database exists, with its two default studies
    code = main([argv[0], *argv[1:2], "--database-url", fresh_database_url, *argv[2:]] if argv[0] == "report"
                else [*argv, "--database-url", fresh_database_url])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and err.count("\n") == 1 and reason in err, err


def test_the_database_url_may_follow_the_action(fresh_database_url, capsys):
    """As people type it: `coachlab study open SLUG --database-url URL` (and `token list ... --database-url URL`)."""
    assert main(["study", "create", "late", "--kind", "dog", "--database-url", fresh_database_url]) == 0
    assert main(["study", "open", "late", "--database-url", fresh_database_url]) == 0
    capsys.readouterr()
    assert main(["study", "--database-url", fresh_database_url, "show", "late", "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out)["status"] == "open"
    assert main(["token", "list", "--format", "json", "--database-url", fresh_database_url]) == 0
    assert json.loads(capsys.readouterr().out) == []
