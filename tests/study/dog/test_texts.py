"""The page's texts as protocol data: the defaults a study starts from, and the refusal of bad texts."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from study.dog.protocol import Protocol, ProtocolError, load_protocol
from study.dog.texts import DEFAULT_CONSENT, Texts

STATIC = Path(__file__).resolve().parents[3] / "static" / "dog"
COACHLAB = str(Path(sys.executable).with_name("coachlab"))
CONSENT = {"researcher": "Dr A. Lovelace", "institution": "Analytical University", "contact": "ada@example.org",
           "ethics_approval": "AU-IRB 2026-042", "payment": "£1.50", "duration": "About 3 minutes.",
           "summary": "A study of teaching.", "points": ["Voluntary."], "agree": "I agree"}


def test_the_default_texts_disclose_the_design_and_say_how_long_it_takes():
    texts = Protocol().texts
    debrief = " ".join(texts.debrief.paragraphs)
    assert "pre-programmed" in debrief and "did not depend on your feedback" in debrief
    assert texts.consent.duration == "About 3 minutes."
    assert [q.id for q in texts.comprehension.questions] == ["avoid", "goal"]
    items = {i.id: i for i in texts.questionnaire.items}
    assert {i.kind for i in items.values()} == {"text", "choice", "scale"}
    assert "decide what feedback" in items["strategy"].question and "learning" in items["learning"].question


def test_the_page_holds_no_copy_of_the_texts():
    page = "".join(p.read_text() for p in STATIC.iterdir() if p.suffix in (".html", ".js"))
    defaults = Texts()
    for text in [defaults.title, DEFAULT_CONSENT.summary, *DEFAULT_CONSENT.points, defaults.instructions.paragraphs[0],
                 *defaults.debrief.paragraphs, defaults.comprehension.questions[0].question]:
        assert text not in page


def test_the_check_never_sends_its_right_answers():
    dumped = json.dumps(Protocol().texts.model_dump())
    assert "correct" not in dumped and "The green squares" in dumped


def test_a_researcher_replaces_parts_and_keeps_the_rest(tmp_path):
    path = tmp_path / "p.json"
    path.write_text(json.dumps({"texts": {"title": "Teach a robot", "consent": CONSENT, "questionnaire": None}}))
    texts = load_protocol(path).texts
    assert (texts.title, texts.consent.researcher, texts.questionnaire) == ("Teach a robot", "Dr A. Lovelace", None)
    assert texts.debrief == Texts().debrief


@pytest.mark.parametrize("texts, reason", [
    ({"consent": {k: v for k, v in CONSENT.items() if k != "contact"}}, "texts.consent.contact: Field required"),
    ({"title": "<b>Dogs</b>"}, "texts.title: must be plain text, not HTML (found '<b')"),
    ({"consent": {**CONSENT, "payment": "&pound;2"}}, "texts.consent.payment: must be plain text, not HTML (found '&pound;')"),
    ({"instructions": {"heading": "Task", "paragraphs": ["  "]}}, "texts.instructions.paragraphs.0: must not be empty"),
    ({"comprehension": {"heading": "Q", "retry": "Again", "questions": [
        {"id": "a", "question": "Where?", "choices": ["here", "there"], "correct": "nowhere"}]}},
     "question 'a': correct answer 'nowhere' is not one of its choices"),
    ({"questionnaire": {"heading": "Q", "intro": "I", "items": [{"id": "x", "kind": "choice", "question": "?"}]}},
     "item 'x': a choice item needs at least two choices"),
    ({"consent": {**CONSENT, "ethic_approval": "typo"}}, "texts.consent.ethic_approval: Extra inputs are not permitted"),
])
def test_bad_texts_are_refused_in_one_line(tmp_path, texts, reason):
    path = tmp_path / "p.json"
    path.write_text(json.dumps({"texts": texts}))
    with pytest.raises(ProtocolError) as err:
        load_protocol(path)
    assert reason in str(err.value) and "\n" not in str(err.value)


@pytest.mark.slow
def test_serve_refuses_bad_texts_at_start_up_with_exit_2(tmp_path):
    path = tmp_path / "p.json"
    path.write_text(json.dumps({"texts": {"debrief": {"heading": "Thanks", "paragraphs": ["<script>x</script>"],
                                                      "code_note": "Keep it."}}}))
    run = subprocess.run([COACHLAB, "serve", "--protocol", str(path),
                          "--database-url", f"sqlite:///{tmp_path / 's.db'}"], capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and run.stderr.count("\n") == 1
    assert "texts.debrief.paragraphs.0: must be plain text, not HTML" in run.stderr
    assert not (tmp_path / "s.db").exists()
