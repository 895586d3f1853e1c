"""The parts of a study page's texts as validated data: consent, instructions, a check, a questionnaire, a debrief.

Each study's texts are made of these parts (study.dog.texts, study.robot_study.texts),
with that study's defaults. Everything is plain text: the page sets it with
`textContent`, and markup is refused so that a researcher never sees their tags printed.
"""

from __future__ import annotations

import re
from typing import Annotated, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator

MARKUP = re.compile(r"<\s*[/!?a-zA-Z]|&(#\d+|#x[0-9a-fA-F]+|[a-zA-Z]+);")


def _plain(text: str) -> str:
    text = text.strip()
    if not text:
        raise ValueError("must not be empty")
    found = MARKUP.search(text)
    if found:
        raise ValueError(f"must be plain text, not HTML (found {found.group(0)!r})")
    return text


PlainText = Annotated[str, Field(max_length=2000), AfterValidator(_plain)]
ItemId = Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]{0,39}$")]


class TextPart(BaseModel):
    """A part of a page's texts: frozen, and a protocol may give no field the part does not have."""

    model_config = ConfigDict(frozen=True, extra="forbid")


class Consent(TextPart):
    """The consent screen. Every field is required when a protocol gives its own."""

    researcher: PlainText
    institution: PlainText
    contact: PlainText = Field(description="How a participant reaches the researcher (e-mail, platform message).")
    ethics_approval: PlainText = Field(description="The ethics board and approval id.")
    payment: PlainText
    duration: PlainText
    summary: PlainText = Field(description="What the study is, in a sentence or two.")
    points: list[PlainText] = Field(min_length=1, description="What taking part means, one bullet each.")
    agree: PlainText = Field(description="The label of the button that gives consent.")


class Instructions(TextPart):
    heading: PlainText
    paragraphs: list[PlainText] = Field(min_length=1, description="The grid is drawn after the first paragraph.")


class CheckQuestion(TextPart):
    """One single-choice question of the comprehension check."""

    id: ItemId
    question: PlainText
    choices: list[PlainText] = Field(min_length=2)
    correct: PlainText = Field(exclude=True, description="The right choice; never sent to the page.")

    @model_validator(mode="after")
    def _correct_is_a_choice(self) -> CheckQuestion:
        if self.correct not in self.choices:
            raise ValueError(f"question {self.id!r}: correct answer {self.correct!r} is not one of its choices")
        if len(set(self.choices)) != len(self.choices):
            raise ValueError(f"question {self.id!r}: choices repeat")
        return self


class Comprehension(TextPart):
    """Asked after the instructions; a wrong answer shows the instructions again."""

    heading: PlainText
    questions: list[CheckQuestion] = Field(min_length=1)
    retry: PlainText = Field(description="Shown above the instructions after a wrong answer.")

    @model_validator(mode="after")
    def _unique_ids(self) -> Comprehension:
        refuse_repeats([q.id for q in self.questions], "question")
        return self


class QuestionnaireItem(TextPart):
    """One question after the last episode: free text, a single choice, or a scale."""

    id: ItemId
    kind: Literal["text", "choice", "scale"]
    question: PlainText
    required: bool = True
    choices: list[PlainText] = Field([], description="kind 'choice' only: at least two.")
    scale_min: int = Field(1, description="kind 'scale' only.")
    scale_max: int = Field(7, description="kind 'scale' only.")
    min_label: PlainText | None = Field(None, description="kind 'scale' only: what the lowest point means.")
    max_label: PlainText | None = Field(None, description="kind 'scale' only: what the highest point means.")

    @model_validator(mode="after")
    def _shape(self) -> QuestionnaireItem:
        if self.kind == "choice" and len(self.choices) < 2:
            raise ValueError(f"item {self.id!r}: a choice item needs at least two choices")
        if self.kind != "choice" and self.choices:
            raise ValueError(f"item {self.id!r}: only a choice item has choices")
        if self.kind == "scale" and not (self.scale_min < self.scale_max <= self.scale_min + 10):
            raise ValueError(f"item {self.id!r}: the scale must run upwards over 2 to 11 points")
        return self


class Questionnaire(TextPart):
    heading: PlainText
    intro: PlainText
    items: list[QuestionnaireItem] = Field(min_length=1)

    @model_validator(mode="after")
    def _unique_ids(self) -> Questionnaire:
        refuse_repeats([i.id for i in self.items], "item")
        return self


class Debrief(TextPart):
    heading: PlainText
    paragraphs: list[PlainText] = Field(min_length=1)
    code_note: PlainText = Field(description="Under the completion code when no platform takes it automatically.")


def refuse_repeats(ids: list[str], what: str) -> None:
    repeated = sorted({i for i in ids if ids.count(i) > 1})
    if repeated:
        raise ValueError(f"{what} id {repeated[0]!r} is used twice")
