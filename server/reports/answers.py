"""Exported answers joined to the protocol's view of each move: the one place that does so.

`analysis` reads exported rows and fits models to numbers; `study` knows what a move
is worth and what a participant believes the dog does. `answers_for` hands each
participant's trials (from `analysis.dog.trials`) to `study.dog.trainers.judged_moves`
and returns the `analysis.dog.feedback_models.Answers` the fits take. Used by `coachlab report
--models` and `coachlab power --pilot`; not a command.
"""

from __future__ import annotations

from typing import Sequence

from server.reports.sources import ReportError


def answers_for(trials, protocol) -> list:
    """`analysis.dog.trials.ParticipantTrials` -> `analysis.dog.feedback_models.Answers` under `protocol`."""
    from analysis.dog.feedback_models import Answers
    from study.dog.trainers import Move, judged_moves, model_for

    layout = protocol.layout.grid
    green, goal = set(layout.avoid), layout.goal
    model = model_for("policy-dependent")  # only its quality settings are used
    out = []
    for t in trials:
        if t.prior_label not in protocol.behaviours:
            raise ReportError(f"participant {t.participant_id} was told {t.prior_label!r}, "
                             f"which the protocol does not define (pass the study's --protocol)")
        moves = [Move(tuple(a), tuple(b), tuple(b) in green, tuple(b) == goal)
                 for a, b in zip(t.state.tolist(), t.next_state.tolist())]
        q, expected, reward = judged_moves(moves, [p == "training" for p in t.phase],
                                           protocol.path(t.prior_label), layout, model)
        out.append(Answers(t.participant_id, t.condition, t.value, t.touched, q, q - expected, reward))
    return out


def protocol_from(path: str | None):
    """The protocol in `path` (the paper's when None); a bad file is a ReportError."""
    from study.dog.protocol import ProtocolError, load_protocol

    try:
        return load_protocol(path)
    except ProtocolError as exc:
        raise ReportError(str(exc)) from None


def pilot_answers(folder: str, protocol, keep_status: str | None = "completed") -> Sequence:
    """Every answer of the pilot export in `folder` (responses.csv, and participants.csv when
    present to keep only `keep_status`), as `Answers`."""
    from pathlib import Path

    from analysis.dog.trials import participant_trials
    from analysis.load import DataError, participant_status, read_csv

    base = Path(folder)
    try:
        rows = read_csv(base / "responses.csv")
        keep = None
        if keep_status is not None and (base / "participants.csv").exists():
            statuses = participant_status(read_csv(base / "participants.csv"))
            keep = {pid for pid, status in statuses.items() if status == keep_status}
        trials = participant_trials(rows, keep=keep)
    except DataError as exc:
        raise ReportError(f"--pilot {folder}: {exc}") from None
    if len(trials) < 2:
        raise ReportError(f"--pilot {folder}: {len(trials)} {keep_status or ''} participant(s); a fit needs at least 2")
    return answers_for(trials, protocol)
