"""analysis.load: the measured trial per participant, and one-line reasons for bad input."""

import json

import numpy as np
import pytest

from analysis.facts import facts_from
from analysis.load import (
    DataError,
    Measure,
    load_csv,
    measure_sample,
    participant_status,
)
from tests.analysis.conftest import SEED_STUDY


def test_picks_the_measured_trial_per_condition(tmp_path, seed_like, response_rows, write_csv):
    path = write_csv(tmp_path / "responses.csv", response_rows(seed_like))
    sample = load_csv(path)
    for condition, values in seed_like.items():
        assert np.array_equal(sample.values[condition], np.asarray(values, dtype=float))
        assert len(sample.participants[condition]) == len(values)
    assert sample.status is None and sample.excluded == 0


def test_other_trial_can_be_measured(tmp_path, seed_like, response_rows, write_csv):
    path = write_csv(tmp_path / "responses.csv", response_rows(seed_like, distractor=-3))
    sample = load_csv(path, measure=Measure(episode=3, step=1))
    assert all(set(v.tolist()) == {-3.0} for v in sample.values.values())


def test_participants_filter_keeps_completed_only(tmp_path, seed_like, response_rows, write_csv):
    rows = response_rows(seed_like)
    path = write_csv(tmp_path / "responses.csv", rows)
    ids = sorted({r["participant_id"] for r in rows})
    dropped = {ids[0], ids[5]}
    people = [{"participant_id": i, "status": "abandoned" if i in dropped else "completed"} for i in ids]
    ppath = write_csv(tmp_path / "participants.csv", people)
    sample = load_csv(path, ppath)
    assert sample.status == "completed" and sample.excluded == 2
    assert sum(len(v) for v in sample.values.values()) == len(ids) - 2
    assert not dropped & {p for ps in sample.participants.values() for p in ps}
    everyone = load_csv(path, ppath, keep_status=None)
    assert sum(len(v) for v in everyone.values.values()) == len(ids)


def test_rows_from_the_database_may_hold_numbers_and_neutralised_text(response_rows):
    rows = response_rows({"improving": [5], "steady": [-5], "degrading": [-25]})
    rows[2]["value"] = "'-25"  # spreadsheet-neutralised cell, as the export writes text
    rows[6]["episode"] = "3"
    sample = measure_sample(rows, source="responses table")
    assert sample.values["improving"].tolist() == [-25.0]  # rows[2] is improving's measured trial
    assert sample.values["steady"].tolist() == [-5.0]


@pytest.mark.parametrize("column", ["value", "condition", "episode", "participant_id"])
def test_missing_column_is_named(tmp_path, seed_like, column, response_rows, write_csv):
    rows = response_rows(seed_like)
    columns = [c for c in rows[0] if c != column]
    path = write_csv(tmp_path / "responses.csv", rows, columns)
    with pytest.raises(DataError, match=f"responses.csv: missing column '{column}'"):
        load_csv(path)


@pytest.mark.parametrize("bad", ["50.5", "-51", "inf", "nan", "lots"])
def test_value_outside_slider_is_refused_with_its_line(tmp_path, seed_like, bad, response_rows, write_csv):
    rows = response_rows(seed_like)
    rows[9]["value"] = bad  # a distractor row: every row is checked, not just the measure
    path = write_csv(tmp_path / "responses.csv", rows)
    with pytest.raises(DataError, match=r"responses.csv line 11: value") as info:
        load_csv(path)
    assert "\n" not in str(info.value)


def test_condition_without_participants_is_named(tmp_path, seed_like, response_rows, write_csv):
    path = write_csv(tmp_path / "responses.csv", response_rows({**seed_like, "steady": []}))
    (tmp_path / "study.json").write_text(json.dumps(SEED_STUDY))  # the study's conditions, beside the export
    with pytest.raises(DataError, match="no participant in condition 'steady' answered training episode 3 step 0"):
        load_csv(path)


def test_status_filter_can_empty_a_condition(tmp_path, seed_like, response_rows, write_csv):
    rows = response_rows(seed_like)
    path = write_csv(tmp_path / "responses.csv", rows)
    people = [{"participant_id": r["participant_id"],
               "status": "abandoned" if r["condition"] == "degrading" else "completed"} for r in rows]
    with pytest.raises(DataError, match="no completed participant in condition 'degrading'"):
        load_csv(path, write_csv(tmp_path / "participants.csv", people))


def test_unknown_condition_and_conflicting_answers(seed_like, response_rows):
    rows = response_rows({**seed_like, "sideways": [3]})
    with pytest.raises(DataError, match="unknown condition 'sideways'"):
        measure_sample(rows, facts=facts_from(SEED_STUDY))
    rows = response_rows(seed_like)
    rows.append({**rows[2], "value": 49})
    with pytest.raises(DataError, match="two different answers"):
        measure_sample(rows)


def test_missing_files_and_columns_of_participants(tmp_path, seed_like):
    with pytest.raises(DataError, match="no such file"):
        load_csv(tmp_path / "nope.csv")
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    with pytest.raises(DataError, match="empty file"):
        load_csv(empty)
    with pytest.raises(DataError, match="participants.csv: missing column 'status'"):
        participant_status([{"participant_id": "x", "state": "completed"}])


def test_only_one_cohort_is_analysed_and_the_others_are_counted(seed_like, response_rows):
    from analysis.dog.report import build_report, to_markdown

    rows = response_rows(seed_like)
    marks = {"imp-0": "pilot", "imp-1": "pilot", "ste-0": "synthetic", "deg-0": "synthetic", "deg-1": "synthetic"}
    for row in rows:
        row["cohort"] = marks.get(row["participant_id"], "live")
    sample = measure_sample(rows, facts=facts_from(SEED_STUDY))
    assert (sample.cohort, sample.left_out) == ("live", {"pilot": 2, "synthetic": 3})
    assert [len(v) for v in sample.values.values()] == [len(seed_like[c]) - n for c, n in
                                                         (("improving", 2), ("steady", 1), ("degrading", 2))]
    assert "N = 37: live participants only (status unknown or ignored; left out: 2 pilot, 3 synthetic)." in to_markdown(build_report(sample))
    pilots = measure_sample(rows, facts=facts_from(SEED_STUDY), keep_cohort=None)
    assert sum(len(v) for v in pilots.values.values()) == 42 and pilots.left_out == {}
