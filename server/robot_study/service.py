"""The robot study's participant path on the server: register, practise, train, be tested, answer, finish.

Plain functions with keyword-only arguments, as the dog study's services. A participant is
registered by server.participants.service.register (study "robot": balanced over the protocol's
algorithms, race-safe, one participation per worker across both studies); their practice
and training are live sessions with time budgets (server/live/), whose tokens are derived
from the participant's own token (HMAC), so the server stores neither in the clear and a
reload finds both again. The phases only move forward:

    practice -> training    when the practice's budget is spent     (POST .../training)
    training -> testing     when the training's budget is spent     (POST .../test)
    testing -> questionnaire (or done)   when every test episode is stored (the job, jobs.py)
    questionnaire -> done   with the answers                        (POST .../questionnaire)
"""

from __future__ import annotations

import hashlib
import hmac
import random
from dataclasses import dataclass

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from server.core.db import utcnow
from server.core.errors import OTHER_PARTICIPANT, OTHER_STUDY, Conflict, Invalid
from server.live import store
from server.live.tables import LiveSessionRow
from server.participants import forms
from server.participants import service as participants
from server.participants.service import ParticipantRecord
from server.participants.tables import Participant
from server.robot_study.tables import RobotRun, RobotTestEpisode
from study.live import Event
from study.robot_study.evaluation import curve_steps
from study.robot_study.protocol import PRACTICE_LEARNER, RobotProtocol, steps

PRACTICE_NOT_OVER = "the practice is not over yet"
TRAINING_NOT_OVER = "the training time is not used up yet"
PRACTICE_FIRST = "the practice comes first"
TEST_FIRST = "the questionnaire comes after the test"
OWN_BUDGET = "a budget of its own is for synthetic participants from a direct link only"


def live_token(participant_token: str, purpose: str) -> str:
    """The token of the participant's practice or training session, derived from their own."""
    return hmac.new(participant_token.encode(), f"coachlab robot study: {purpose}".encode(), hashlib.sha256).hexdigest()


def _session_owner(session: Session, session_id: str) -> tuple[str, str] | None:
    """(participant id, study) of the robot-study participant whose practice or training session this is."""
    row = session.execute(select(Participant.id, Participant.study).join(
        RobotRun, RobotRun.participant_id == Participant.id).where(
        (RobotRun.practice_session_id == session_id) | (RobotRun.training_session_id == session_id))).first()
    return None if row is None else (row.id, row.study)


def socket_token_refusal(*, session: Session, session_id: str, token: str) -> str | None:
    """Why a live socket's token, not its session's, is refused as someone else's (server.live.runner's
    `token_refusal`): a robot-study participant's, or one of their sessions', of another study
    (OTHER_STUDY) or the same (OTHER_PARTICIPANT), as every HTTP route of the study refuses it with 403.
    None: the token is no participant's (the socket's 4401)."""
    mine = participants.find_by_token(session=session, token=token)
    owner = (mine.id, mine.study) if mine is not None else None
    if owner is None and (other := store.find_by_token(session=session, token=token)) is not None:
        owner = _session_owner(session, other.id)
    if owner is None:
        return None
    target = _session_owner(session, session_id)
    return OTHER_STUDY if target is None or target[1] != owner[1] else OTHER_PARTICIPANT


def _run(session: Session, participant: ParticipantRecord, lock: bool = False) -> RobotRun:
    query = select(RobotRun).where(RobotRun.participant_id == participant.id)
    return session.scalar(query.with_for_update() if lock else query)


def _setup(behavior: str) -> list[Event]:
    """The scene a participant starts from: only the objects the behaviour uses."""
    return [] if behavior == "cylinder" else [Event("remove_cylinder")]


def register(*, session: Session, body, token: str | None, protocol: RobotProtocol, active_minutes: float,
             rng: random.Random, cohort: str, study: str = "robot", excluded: tuple[str, ...] | list[str] = (),
             status: str = "open") -> tuple[ParticipantRecord, str, bool]:
    """A new robot-study participant with their practice session, or the token's own (created=False).

    `body` is a RobotRegistration: the dog study's Registration plus, for synthetic
    participants from a direct link only, budgets of their own (`coachlab crowd`)."""
    own = body.budget_seconds is not None or body.practice_seconds is not None
    if own and (body.cohort != "synthetic" or body.platform != "direct"):
        raise Invalid(OWN_BUDGET)
    participant, token, created = participants.register(
        session=session, body=body.registration(), token=token, conditions={a: "" for a in protocol.algorithms},
        active_minutes=active_minutes, rng=rng, cohort=cohort, study=study, excluded=excluded, status=status)
    if created:
        practice_step = steps(body.practice_seconds) if body.practice_seconds else protocol.practice_step
        algorithm, overrides = PRACTICE_LEARNER
        practice, _ = store.new_session(session=session, algorithm=algorithm, seed=None,
                                        label=f"robot study {participant.id} practice", agent_overrides=overrides,
                                        limit_step=practice_step, token=live_token(token, "practice"),
                                        setup=_setup(protocol.behavior))
        now = utcnow()
        session.add(RobotRun(participant_id=participant.id, behavior=protocol.behavior, phase="practice",
                             practice_step=practice_step,
                             budget_step=steps(body.budget_seconds) if body.budget_seconds else protocol.budget_step,
                             practice_session_id=practice.id, test_episodes=protocol.test_episodes,
                             created_at=now, updated_at=now))
        session.flush()
    return participant, token, created


def _live(session: Session, session_id: str | None, token: str, purpose: str) -> dict | None:
    if session_id is None:
        return None
    row = session.get(LiveSessionRow, session_id)
    return {"session_id": row.id, "token": live_token(token, purpose), "limit_step": row.limit_step,
            "step": row.step, "t": round(row.t, 3)}


def _spent(session: Session, session_id: str) -> bool:
    row = session.get(LiveSessionRow, session_id)
    return row.limit_step is not None and row.step >= row.limit_step


def state(*, session: Session, participant: ParticipantRecord, token: str, protocol: RobotProtocol,
          prolific_completion_url: str | None) -> dict:
    """Where the participant is (the page resumes from this), their live sessions and, once done, the debrief."""
    run = _run(session, participant)
    done = session.scalar(select(func.count()).select_from(RobotTestEpisode)
                          .where(RobotTestEpisode.participant_id == participant.id))
    out = {"participant_id": participant.id, "phase": run.phase, "behavior": run.behavior,
           "objects": protocol.objects, "cohort": participant.cohort,
           "practice": _live(session, run.practice_session_id, token, "practice"),
           "training": _live(session, run.training_session_id, token, "training"),
           "test": {"episodes": run.test_episodes, "done": done, "score": run.score,
                    "playback_speed": protocol.playback_speed},
           "done": None, "debrief": None, "algorithm": None}
    if run.phase == "done":
        out["done"] = participants.completion(participant, prolific_completion_url).model_dump()
        out["debrief"], out["algorithm"] = protocol.debrief(participant.condition), participant.condition
    return out


def start_training(*, session: Session, participant: ParticipantRecord, token: str, protocol: RobotProtocol) -> bool:
    """Practice -> training: the training session, with the assigned algorithm, the protocol's reading and the
    budget. False: already."""
    run = _run(session, participant, lock=True)
    if run.phase != "practice":
        return False
    if not _spent(session, run.practice_session_id):
        raise Conflict(PRACTICE_NOT_OVER)
    training, _ = store.new_session(session=session, algorithm=participant.condition, seed=None,
                                    label=f"robot study {participant.id} training", limit_step=run.budget_step,
                                    token=live_token(token, "training"), setup=_setup(run.behavior),
                                    reading=protocol.reading)
    run.training_session_id, run.phase, run.updated_at = training.id, "training", utcnow()
    return True


def start_test(*, session: Session, participant: ParticipantRecord) -> bool:
    """Training -> testing, once the budget is spent and stored. False: already past it."""
    run = _run(session, participant, lock=True)
    if run.phase == "practice":
        raise Conflict(PRACTICE_FIRST)
    if run.phase != "training":
        return False
    if not _spent(session, run.training_session_id):
        raise Conflict(TRAINING_NOT_OVER)
    run.phase, run.updated_at = "testing", utcnow()
    return True


def test_progress(*, session: Session, participant: ParticipantRecord) -> dict:
    """Whether the test is under way, how many episodes it has and the score once done."""
    run = _run(session, participant)
    return {"testing": run.phase == "testing", "total": run.test_episodes, "score": run.score}


def test_episodes(*, session: Session, participant: ParticipantRecord, first: int) -> list[dict]:
    """The stored test episodes from number `first` on, in order."""
    rows = session.scalars(select(RobotTestEpisode).where(RobotTestEpisode.participant_id == participant.id,
                                                          RobotTestEpisode.k >= first).order_by(RobotTestEpisode.k))
    return [{"k": e.k, "success": e.success, "seconds": e.seconds, "frames": e.frames} for e in rows]


def record_questionnaire(*, session: Session, participant: ParticipantRecord, body, protocol: RobotProtocol) -> tuple[int, bool]:
    """The questionnaire after the test, then done (the participant completed). (items, created)."""
    run = _run(session, participant, lock=True)
    items, created = forms.record_questionnaire(
        session=session, participant=participant, body=body, questionnaire=protocol.texts.questionnaire,
        not_yet=None if run.phase in ("questionnaire", "done") else TEST_FIRST)
    if run.phase == "questionnaire":
        _finish(session, run, participant.id)
    return items, created


def _finish(session: Session, run: RobotRun, participant_id: str) -> None:
    now = utcnow()
    run.phase, run.updated_at = "done", now
    participants.complete(session=session, participant_id=participant_id, at=now)


# ----------------------------------------------------------------- the jobs' side (jobs.py)
@dataclass(frozen=True)
class JobTodo:
    session_id: str
    behavior: str
    missing: list[int]
    """Test episodes not stored yet."""
    curve_steps: list[int]
    """Where the curve is still to be measured (empty: done, or the test first)."""


def unfinished_jobs(*, session: Session) -> list[str]:
    """Participants whose test or curve is still to compute."""
    return list(session.scalars(select(RobotRun.participant_id).where(
        RobotRun.phase.in_(("testing", "questionnaire", "done")), RobotRun.curve.is_(None),
        RobotRun.curve_error.is_(None))))


def job_todo(*, session: Session, participant_id: str, curve_every: int) -> JobTodo | None:
    run = session.get(RobotRun, participant_id)
    if run is None or run.phase in ("practice", "training"):
        return None
    stored = set(session.scalars(select(RobotTestEpisode.k).where(RobotTestEpisode.participant_id == participant_id)))
    missing = [k for k in range(run.test_episodes) if k not in stored]
    need_curve = run.curve is None and run.curve_error is None
    return JobTodo(run.training_session_id, run.behavior, missing,
                   curve_steps(run.budget_step, curve_every) if need_curve else [])


def store_episode(*, session: Session, participant_id: str, episode) -> None:
    if session.get(RobotTestEpisode, (participant_id, episode.k)) is None:
        session.add(RobotTestEpisode(participant_id=participant_id, k=episode.k, success=episode.success,
                                     seconds=episode.seconds, frames=episode.frames))


def finish_test(*, session: Session, participant_id: str, questionnaire: bool) -> None:
    """Every episode stored: the score, and the participant moves on."""
    run = session.scalar(select(RobotRun).where(RobotRun.participant_id == participant_id).with_for_update())
    wins = session.scalars(select(RobotTestEpisode.success).where(RobotTestEpisode.participant_id == participant_id)).all()
    if len(wins) < run.test_episodes:
        return
    run.score, run.updated_at = sum(wins) / run.test_episodes, utcnow()
    if run.phase == "testing":
        if questionnaire:
            run.phase = "questionnaire"
        else:
            _finish(session, run, participant_id)


def store_curve(*, session: Session, participant_id: str, steps: list[int], shares: list[float], dt: float,
                error: str | None) -> None:
    run = session.scalar(select(RobotRun).where(RobotRun.participant_id == participant_id).with_for_update())
    run.curve = [{"t": round(s * dt, 3), "step": s, "success": round(v, 6)} for s, v in zip(steps, shares)]
    run.curve_error, run.updated_at = error, utcnow()
