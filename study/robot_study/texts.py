"""The robot study's words on its page, as validated data, and their defaults.

The parts are the shared ones (study.texts: consent, instructions-like screens, the
questionnaire, the debrief), so a protocol file writes them the same way and the page
fills them with the same code. Texts may name the study's figures with placeholders,
filled in by the server: `{goal}` (what the robot is to learn, from `goals`), `{budget}`
(the training time), `{practice}` (the practice time), `{episodes}` (test episodes) and,
in the debrief only, `{algorithm}` (the assigned learner, from `algorithms`; revealed
once the participant is done). Any other `{word}` is refused.

The defaults explain +1, +4 and -1, differential feedback and diminishing returns in
plain words, the way the paper's trainer used them (docs/robot-study.md).
"""

from __future__ import annotations

import re

from pydantic import Field, model_validator

from study.texts import (
    Consent,
    Debrief,
    Instructions,
    PlainText,
    Questionnaire,
    QuestionnaireItem,
    TextPart,
)

__all__ = ["RobotTexts", "PLACEHOLDERS", "fill"]

PLACEHOLDERS = ("goal", "budget", "practice", "episodes", "algorithm")
FIELD = re.compile(r"\{([^{}]*)\}")

GOALS = {
    "follow": "Teach the robot to follow the pink ball: to turn towards it and drive up to it, wherever you put it.",
    "push-pull": "Teach the robot to keep its distance from the pink ball: to drive towards it when it is far away "
                 "and to back away when it is close.",
    "cylinder": "Teach the robot to drive to the orange cylinder. Tip: first teach it to follow the pink ball, then "
                "use the ball to lead it to the cylinder and give +4 when it gets there.",
}

ALGORITHMS = {
    "coach": "COACH (Convergent Actor-Critic by Humans), which reads each press as a judgement of what the robot "
             "just did compared with what it usually does",
    "tamer": "TAMER, which reads each press as a reward for what the robot just did and learns to predict the "
             "rewards you would give",
}

DEFAULT_CONSENT = Consent(
    researcher="The CoachLab research team",
    institution="CoachLab (set texts.consent in the robot protocol file for your own study)",
    contact="Reply to this study's listing on the platform that sent you here.",
    ethics_approval="No approval id set (a demonstration deployment).",
    payment="As stated in the study's listing.",
    duration="About 8 minutes.",
    summary="This is a research study on how people teach robots. You will teach a simulated robot a simple task "
            "by pressing keys or buttons that tell it when it does well and when it does badly.",
    points=[
        "There are no right or wrong ways to teach: do what you think works.",
        "We record every press with its time, what the robot did, your answers, and the platform ids needed to pay "
        "you. No names, no e-mail.",
        "Taking part is voluntary; you may stop at any time by closing this page.",
    ],
    agree="I agree, start",
)

DEFAULT_INSTRUCTIONS = Instructions(
    heading="How to teach the robot",
    paragraphs=[
        "{goal} You see the robot from above (blue, with a white line showing where it faces) and through its "
        "camera. Move the ball by dragging it with the mouse or a finger.",
        "The robot learns only from you. Press +1 (the 1 key or the up arrow) just after it does something good, "
        "and -1 (the minus key or the down arrow) just after it does something bad. Press +4 (the 4 key) for "
        "something especially good, such as reaching the ball.",
        "Say how much better it got: when the robot does something right that it did not do before, reward it at "
        "once, and press +1 twice quickly for a big step forward. That is differential feedback.",
        "Once it does something reliably, you need not keep rewarding it: give less feedback for what it already "
        "does well and save your presses for what still goes wrong. Saying nothing is fine. These are diminishing "
        "returns.",
        "Press as soon as you see something: your feedback counts for what the robot did a moment before. The space "
        "bar pauses the robot (the training clock stops while it is paused) and the R key puts it back in the "
        "middle if it gets stuck.",
        "First comes a practice of {practice} with a robot that cannot learn, to try the keys. Then you train your "
        "robot for {budget}, and finally it is tested, with learning switched off, while you watch.",
    ],
)

DEFAULT_PRACTICE = Instructions(
    heading="Practice",
    paragraphs=["This robot cannot learn anything: try the keys and buttons and drag the ball around. Nothing you do "
                "here counts. The practice ends by itself after {practice} of robot time."],
)

DEFAULT_TRAINING = Instructions(
    heading="Train your robot",
    paragraphs=["{goal} You have {budget} of training time; the clock runs only while the robot moves."],
)

DEFAULT_TEST = Instructions(
    heading="Testing your robot",
    paragraphs=["Learning is now switched off. The robot is tested {episodes} times, each time with the ball in a new "
                "place it has not seen. Watch how it does: this is not a test of you."],
)

DEFAULT_QUESTIONNAIRE = Questionnaire(
    heading="A few questions about your training",
    intro="Almost done. Your answers help us understand how people teach.",
    items=[
        QuestionnaireItem(id="learned", kind="scale", question="How well did the robot learn what you taught it?",
                          min_label="not at all", max_label="perfectly"),
        QuestionnaireItem(id="difficulty", kind="scale", question="How hard was it to teach the robot?",
                          min_label="very easy", max_label="very hard"),
        QuestionnaireItem(id="strategy", kind="text", required=False,
                          question="How did you decide when to press +1, +4 or -1? (optional)"),
    ],
)

DEFAULT_DEBRIEF = Debrief(
    heading="Thank you!",
    paragraphs=[
        "Your robot learned with {algorithm}.",
        "Everyone in this study teaches the same robot, but its learning algorithm is chosen at random for each "
        "person and not told until the end: half learn with COACH, half with TAMER. We compare how well the robots "
        "of many ordinary people learn with each, to find which algorithm learns better from the way people "
        "actually give feedback.",
        "If you would rather your data were not used, contact the researcher with your completion code and it "
        "will be deleted.",
    ],
    code_note="Copy this code and keep it: the researcher will ask for it to confirm that you took part.",
)


class RobotTexts(TextPart):
    """Every text of the robot study's page; each part defaults to the wording above."""

    title: PlainText = "Teach a robot"
    consent: Consent = DEFAULT_CONSENT
    instructions: Instructions = DEFAULT_INSTRUCTIONS
    practice: Instructions = DEFAULT_PRACTICE
    training: Instructions = DEFAULT_TRAINING
    test: Instructions = DEFAULT_TEST
    questionnaire: Questionnaire | None = Field(DEFAULT_QUESTIONNAIRE, description="null: no questionnaire.")
    debrief: Debrief = DEFAULT_DEBRIEF
    goals: dict[str, PlainText] = Field(GOALS, description="{goal}, per behaviour.")
    algorithms: dict[str, PlainText] = Field(ALGORITHMS, description="{algorithm} in the debrief, per algorithm.")

    @model_validator(mode="after")
    def _known_placeholders(self) -> RobotTexts:
        for where, text in _strings(self.model_dump(exclude={"goals", "algorithms"})):
            for name in FIELD.findall(text):
                allowed = PLACEHOLDERS if where.startswith("debrief") else PLACEHOLDERS[:-1]
                if name not in allowed:
                    raise ValueError(f"{where}: unknown placeholder {{{name}}} (known: "
                                     + ", ".join(f"{{{p}}}" for p in allowed) + ")")
        return self


def _strings(value, where: str = ""):
    """(dotted path, text) of every string in a dumped model."""
    if isinstance(value, str):
        yield where, value
    elif isinstance(value, dict):
        for k, v in value.items():
            yield from _strings(v, f"{where}.{k}" if where else k)
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _strings(v, f"{where}.{i}")


def fill(value, values: dict[str, str]):
    """`value` (a dumped text part) with the placeholders in `values` filled; others stay as written."""
    if isinstance(value, str):
        return FIELD.sub(lambda m: values.get(m.group(1), m.group(0)), value)
    if isinstance(value, dict):
        return {k: fill(v, values) for k, v in value.items()}
    if isinstance(value, list):
        return [fill(v, values) for v in value]
    return value
