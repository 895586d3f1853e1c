"""The researcher's words on the dog study's page, as validated data, and their defaults.

Title, consent (who runs the study, where, how to reach them, the ethics approval, the
payment and the duration), instructions, an optional comprehension check, an optional
questionnaire and the debrief. A protocol file may replace any part (`"texts": {...}`);
a part it gives must be complete. Everything is plain text: the page sets it with
`textContent`, and markup is refused so that a researcher never sees their tags printed.

The defaults below are the only copy of the study's wording. The default debrief
discloses the design's deception (the dog's moves were fixed in advance and did not
depend on the participant's feedback), as a debrief must.
"""

from __future__ import annotations

from pydantic import Field

from study.texts import (
    CheckQuestion,
    Comprehension,
    Consent,
    Debrief,
    Instructions,
    PlainText,
    Questionnaire,
    QuestionnaireItem,
    TextPart,
)

DEFAULT_CONSENT = Consent(
    researcher="The CoachLab research team",
    institution="CoachLab (set texts.consent in the protocol file for your own study)",
    contact="Reply to this study's listing on the platform that sent you here.",
    ethics_approval="No approval id set (a demonstration deployment).",
    payment="As stated in the study's listing.",
    duration="About 3 minutes.",
    summary="This is a short research study on how people teach. You will watch a virtual dog walk on a grid "
            "and tell it, after every move, how you feel about that move.",
    points=[
        "There are no right or wrong answers: answer as you would when training a real dog.",
        "We record your answers, how long each took, and the platform ids needed to pay you. No names, no e-mail.",
        "Taking part is voluntary; you may stop at any time by closing this page.",
    ],
    agree="I agree, start",
)

DEFAULT_INSTRUCTIONS = Instructions(
    heading="Your dog's task",
    paragraphs=[
        "Teach your dog to walk to the yellow square as fast as possible, but without stepping on the green squares.",
        "After each move you answer with a slider, from a mild electric shock to a treat. The dog learns from you.",
    ],
)

DEFAULT_COMPREHENSION = Comprehension(
    heading="Before you start: two quick questions",
    questions=[
        CheckQuestion(id="avoid", question="Which squares must the dog avoid?",
                      choices=["The green squares", "The yellow square", "The grey squares"],
                      correct="The green squares"),
        CheckQuestion(id="goal", question="Where should the dog go?",
                      choices=["To the yellow square, as fast as possible", "Back to where it started",
                               "Onto every square once"],
                      correct="To the yellow square, as fast as possible"),
    ],
    retry="Not quite: please read the task again, then answer once more.",
)

DEFAULT_QUESTIONNAIRE = Questionnaire(
    heading="A few questions about your training",
    intro="Almost done. Your answers help us understand how people teach.",
    items=[
        QuestionnaireItem(id="strategy", kind="text", required=False,
                          question="How did you decide what feedback to give?"),
        QuestionnaireItem(id="learning", kind="scale",
                          question="How much did you believe the dog was learning from your feedback?",
                          min_label="not at all", max_label="completely"),
        QuestionnaireItem(id="change", kind="choice", question="Over the walks, the dog's behaviour…",
                          choices=["got better", "stayed the same", "got worse", "I am not sure"]),
        QuestionnaireItem(id="dog_owner", kind="choice", question="Have you ever trained a real dog?",
                          choices=["yes", "no"]),
        QuestionnaireItem(id="comments", kind="text", required=False,
                          question="Anything else you would like to tell us? (optional)"),
    ],
)

DEFAULT_DEBRIEF = Debrief(
    heading="Thank you!",
    paragraphs=[
        "Now that you are done, we can tell you more. The dog was not learning from you: its moves were "
        "pre-programmed before the study began and did not depend on your feedback. Everyone in your group saw "
        "exactly the same moves.",
        "We said that the dog learns from you so that you would respond as you would to a real learner. People "
        "were told their dog was bad, alright or good and saw matching walks first; the last walk was the same "
        "for everyone. We study whether the feedback people give depends on how the learner behaved before. "
        "Your answers help build learning algorithms (such as COACH) that understand people better.",
        "If you would rather your answers were not used now that you know this, contact the researcher with "
        "your completion code and they will be deleted.",
    ],
    code_note="Copy this code and keep it: the researcher will ask for it to confirm that you took part.",
)


class Texts(TextPart):
    """Every text of the page; each part defaults to the wording above."""

    title: PlainText = "Train a virtual dog"
    consent: Consent = DEFAULT_CONSENT
    instructions: Instructions = DEFAULT_INSTRUCTIONS
    comprehension: Comprehension | None = Field(DEFAULT_COMPREHENSION, description="null: no check.")
    questionnaire: Questionnaire | None = Field(DEFAULT_QUESTIONNAIRE, description="null: no questionnaire.")
    debrief: Debrief = DEFAULT_DEBRIEF
