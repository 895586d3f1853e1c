"""Studies as rows: create, read, change status, copy; the two default studies; each study's protocol.

A study has a kind (dog or robot: which page, protocol and participant path) and a
status that only moves as TRANSITIONS allows:

    draft -> open | closed      open -> paused | closed      paused -> open | closed

A study's protocol is fixed when it is made (a changed protocol is a new study: `copy`);
the two default studies, `dog` and `robot`, take theirs from `coachlab serve --protocol /
--robot-protocol` at every start (the dog's facts checked against its participants', as
`server.dog.export.facts_conflict` does). Plain functions with keyword-only arguments.
"""

from __future__ import annotations

import json
import re
import time
from dataclasses import dataclass, field
from pathlib import Path

from pydantic import BaseModel, ValidationError
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from server.console import audit
from server.core.db import lock_assignment, make_engine, make_session_factory, transaction_memo, utcnow
from server.core.errors import (
    BAD_SLUG,
    BAD_TRANSITION,
    DUPLICATE_SLUG,
    PROTOCOL_FIXED,
    UNKNOWN_EXCLUSION,
    UNKNOWN_STUDY,
    Conflict,
    Invalid,
    NotFound,
)
from server.core.migrate import upgrade
from server.participants.service import count_balances, holding
from server.participants.service import prepare_batch as participants_prepare
from server.participants.tables import Participant
from server.studies.tables import Study
from study.dog.protocol import Protocol
from study.robot_study.protocol import RobotProtocol

KINDS: dict[str, type[BaseModel]] = {"dog": Protocol, "robot": RobotProtocol}
"""A study's kind -> the class its protocol validates as."""
STATUSES = ("draft", "open", "paused", "closed")
TRANSITIONS = {"draft": {"open", "closed"}, "open": {"paused", "closed"}, "paused": {"open", "closed"}, "closed": set()}
DEFAULT_STUDIES = {"dog": "The dog study", "robot": "The robot study"}
"""The default studies' slugs (each its kind's name) and titles: /study/ and /robot-study/ are theirs."""
SLUG_RE = re.compile(r"[a-z0-9][a-z0-9-]{0,63}")


TITLE_MAX = 200
"""The longest title a study may have (the admin API's schema says the same)."""


def check_title(title: str | None) -> str | None:
    if title is not None and len(title) > TITLE_MAX:
        raise Invalid(f"title: at most {TITLE_MAX} characters")
    return title


def check_slug(slug: str) -> str:
    if not isinstance(slug, str) or not SLUG_RE.fullmatch(slug):
        raise Invalid(BAD_SLUG)
    return slug


def validate_protocol(kind: str, data: dict | None) -> BaseModel:
    """The protocol of `kind` from its JSON, checked exactly as `--protocol` / `--robot-protocol` files are
    (study.dog.protocol.load_protocol); None is the kind's default. A refusal names the JSON path at fault.

    It is a Conflict (409), not a 422: the request's schema takes any object as `protocol` (which model
    applies depends on `kind`, and a model's own rules, like a check's right answer being one of its
    choices, are not JSON Schema), and a body its schema admits is not to be refused as malformed."""
    model = KINDS[kind]
    if data is None:
        return model()
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(["protocol", *(str(p) for p in first["loc"])])
        raise Conflict(f"{where}: {first['msg'].removeprefix('Value error, ')}") from None


def facts_of(kind: str, protocol: BaseModel) -> dict:
    """What an analysis needs of a protocol: the dog's `facts()`; a robot protocol's settings without its texts."""
    facts = protocol.facts() if kind == "dog" else protocol.model_dump(mode="json", exclude={"texts"})
    return json.loads(json.dumps(facts))  # as stored: tuples become lists


def get_study(*, session: Session, slug: str, lock: bool = False) -> Study:
    """The study with this slug (NotFound otherwise); `lock` holds its row to the end of the transaction.

    Read once per transaction, without an autoflush: a batched transaction (server.core.transactions)
    asks for its study once per job, and the identity map holds a row only while someone does."""
    held = transaction_memo(session, "studies")
    study = None if lock else held.get(slug)
    if study is None:
        with session.no_autoflush:
            study = session.get(Study, slug, with_for_update=lock or None)
        if study is None:
            raise NotFound(UNKNOWN_STUDY)
        held[slug] = study
    return study


def hold_studies(*, session: Session, slugs: set[str]) -> None:
    """Read these studies by one query into the transaction's memo, so that get_study finds them there."""
    held = transaction_memo(session, "studies")
    wanted = sorted(slugs - held.keys())
    if wanted:
        with session.no_autoflush:
            held.update((study.slug, study) for study in session.scalars(select(Study).where(Study.slug.in_(wanted))))


def prepare_batch(*, session: Session, calls: list[dict]) -> list:
    """A batched transaction's reads (server.core.transactions): the participants' prepare_batch, its registrations'
    balances, then every study the batch names (a registration's slug, a found participant's study) by one query,
    not one per study."""
    prepared = participants_prepare(session=session, calls=calls)
    count_balances(session=session, calls=calls)
    slugs = {c["slug"] for c in calls if isinstance(c.get("slug"), str)}
    slugs.update(p.study for ready in prepared if ready for p in ready.values() if p is not None)
    hold_studies(session=session, slugs=slugs)
    return prepared


def study_of_kind(*, session: Session, slug: str, kind: str) -> Study:
    """The study `slug` if it is of `kind` (NotFound for an unknown slug or another kind's study: a page
    of one kind never serves the other's)."""
    study = get_study(session=session, slug=slug)
    if study.kind != kind:
        raise NotFound(UNKNOWN_STUDY)
    return study


def list_studies(*, session: Session) -> list[Study]:
    return list(session.scalars(select(Study).order_by(Study.created_at, Study.slug)))


def _exclusions(session: Session, slug: str, exclude: list[str] | tuple[str, ...]) -> list[str]:
    wanted = sorted({s for s in exclude if s != slug})
    known = set(session.scalars(select(Study.slug).where(Study.slug.in_(wanted)))) if wanted else set()
    if known != set(wanted):
        raise Conflict(UNKNOWN_EXCLUSION)
    return wanted


def create_study(*, session: Session, slug: str, kind: str, title: str | None = None, protocol: dict | None = None,
                 exclude_studies: list[str] | tuple[str, ...] = ()) -> Study:
    """A new study, a draft. Invalid (bad slug, protocol or exclusion) or Conflict (the slug is taken): nothing stored."""
    check_slug(slug)
    check_title(title)
    if kind not in KINDS:
        raise Invalid(f"kind: one of {', '.join(KINDS)}")
    model = validate_protocol(kind, protocol)
    if session.get(Study, slug) is not None:
        raise Conflict(DUPLICATE_SLUG)
    study = Study(slug=slug, kind=kind, title=title if title is not None else slug,
                  protocol=stored(protocol), facts=facts_of(kind, model), status="draft",
                  exclude_studies=_exclusions(session, slug, exclude_studies), created_at=utcnow())
    session.add(study)
    session.flush()
    return study


def change_study(*, session: Session, slug: str, status: str | None = None, title: str | None = None,
                 exclude_studies: list[str] | None = None, protocol: dict | None = None) -> Study:
    """A study's new status (as TRANSITIONS allows; the same status again changes nothing), title, exclusions or
    protocol (only while it is a draft or has no live participants: after that a change is a new study, `copy`).
    One transaction: a refused change changes nothing."""
    check_title(title)
    study = get_study(session=session, slug=slug, lock=True)
    if protocol is not None:
        model = validate_protocol(study.kind, protocol)
        live = session.scalar(select(func.count()).select_from(Participant).where(
            Participant.study == slug, Participant.cohort == "live"))
        if study.status != "draft" and live:
            raise Conflict(PROTOCOL_FIXED)
        study.protocol, study.facts = stored(protocol), facts_of(study.kind, model)
    if exclude_studies is not None:
        study.exclude_studies = _exclusions(session, slug, exclude_studies)
    if title is not None:
        study.title = title
    if status is not None and status != study.status:
        if status not in TRANSITIONS[study.status]:
            raise Conflict(BAD_TRANSITION)
        now = utcnow()
        if status == "open" and study.opened_at is None:
            study.opened_at = now
        if status == "closed":
            study.closed_at = now
        study.status = status
    return study


def copy_study(*, session: Session, slug: str, new_slug: str, title: str | None = None) -> Study:
    """A new draft with the study's kind, protocol and exclusions (a changed protocol is a new study)."""
    source = get_study(session=session, slug=slug)
    return create_study(session=session, slug=new_slug, kind=source.kind,
                        title=title if title is not None else f"{source.title} (copy)",
                        protocol=source.protocol, exclude_studies=source.exclude_studies)


def stored(data: dict | None) -> dict:
    """A protocol as a study keeps it: the JSON as the researcher gave it ({} for the kind's default), since a
    protocol's dump leaves out what the page must never see (the check's right answers)."""
    return json.loads(json.dumps(data or {}))


def protocol_file_data(path: Path | str | None) -> dict | None:
    """The JSON of a protocol file load_protocol has read already (None: no file, the default)."""
    return None if path is None else json.loads(Path(path).read_text())


def ensure_default_studies(*, session: Session, protocols: dict[str, dict | None]) -> None:
    """The default studies (`dog`, `robot`) serve these protocols (their JSON; None the default): made if missing
    (open, excluding each other), else given the protocol (the caller checks the dog's facts first:
    server.dog.export.facts_conflict)."""
    lock_assignment(session)
    for slug, given in protocols.items():
        data, facts = stored(given), facts_of(slug, validate_protocol(slug, given))
        study = session.get(Study, slug)
        if study is None:
            now = utcnow()
            session.add(Study(slug=slug, kind=slug, title=DEFAULT_STUDIES[slug], protocol=data, facts=facts,
                              status="open", exclude_studies=[s for s in DEFAULT_STUDIES if s != slug],
                              created_at=now, opened_at=now))
        elif (study.protocol, study.facts) != (data, facts):
            study.protocol, study.facts = data, facts


@dataclass(frozen=True)
class Served:
    """A study as a request serves it: its protocol parsed once, the dog's trials computed once."""

    slug: str
    kind: str
    data: dict | None
    """The protocol's JSON it was parsed from: a draft's protocol may change (change_study)."""
    protocol: BaseModel
    trials: dict
    """condition -> its trials (the dog's); empty for the robot."""
    pages: dict = field(default_factory=dict)
    """(status, title) -> the study's page JSON (GET /api/studies/{slug}), encoded once for that state."""


PAGE_FRESH_S = 2.0
"""How long an app answers a study's page (GET /api/studies/{slug}) from the row it last read. A change made in
this app is seen at once; one made by another worker or by `coachlab study` within this time. The page only
informs: registration reads the row in its own transaction and refuses with the status's sentence, as it must
for a page loaded just before the change anyway."""


class StudyProtocols:
    """Each study's parsed protocol, per app, parsed again only when the study's row holds another (a draft's
    changed protocol; the default studies' at start-up). The row, status included, is read by every request
    that acts on the study; the page alone is kept for PAGE_FRESH_S (`page`)."""

    def __init__(self) -> None:
        self._served: dict[str, Served] = {}
        self._kinds: dict[str, str] = {}
        self._pages: dict[str, tuple[float, bytes]] = {}
        self._changed: dict[str, float] = {}

    async def page(self, slug: str, read) -> bytes:
        """The study's page JSON: the one read less than PAGE_FRESH_S ago, unless this app changed the study
        since; else `await read()`'s, kept if no change here came while it read (that read may predate it)."""
        kept = self._pages.get(slug)
        if kept is not None and time.monotonic() - kept[0] < PAGE_FRESH_S:
            return kept[1]
        read_from = time.monotonic()
        page = await read()
        if read_from > self._changed.get(slug, float("-inf")):
            self._pages[slug] = (read_from, page)
        return page

    def reset(self) -> None:
        """Forget every study, as a new app would: the database was emptied behind the app (the tests' wipe)."""
        self.__init__()

    def changed(self, slug: str) -> None:
        """This app changed the study's row (status, title, protocol): its page is read again."""
        self._changed[slug] = time.monotonic()
        self._pages.pop(slug, None)

    def kind_of(self, slug: str) -> str | None:
        """The study's kind if this app has seen the study (a study keeps its kind and is never deleted)."""
        return self._kinds.get(slug)

    def saw(self, study: Study) -> None:
        self._kinds[study.slug] = study.kind

    def served(self, study: Study) -> Served:
        self.saw(study)
        found = self._served.get(study.slug)
        if found is None or (found.kind, found.data) != (study.kind, study.protocol):
            protocol = validate_protocol(study.kind, study.protocol)
            trials = {c: protocol.trials(c) for c in protocol.conditions} if study.kind == "dog" else {}
            found = self._served[study.slug] = Served(study.slug, study.kind, study.protocol, protocol, trials)
        return found


def conditions_of(served: Served) -> list[str]:
    return list(served.protocol.conditions) if served.kind == "dog" else list(served.protocol.algorithms)


def counts(*, session: Session, active_minutes: float, slug: str | None = None) -> dict[str, dict[str, dict[str, dict]]]:
    """Per study, cohort and condition: started, completed, active (holding a place) and abandoned."""
    query = select(Participant.study, Participant.cohort, Participant.condition, func.count(),
                   func.count().filter(Participant.status == "completed"),
                   func.count().filter(holding(active_minutes) & (Participant.status != "completed")))
    if slug is not None:
        query = query.where(Participant.study == slug)
    out: dict = {}
    for study, cohort, condition, started, completed, active in session.execute(
            query.group_by(Participant.study, Participant.cohort, Participant.condition)):
        out.setdefault(study, {}).setdefault(cohort, {})[condition] = {
            "started": started, "completed": completed, "active": active, "abandoned": started - completed - active}
    return out


def describe(study: Study, counted: dict, *, detail: bool = False) -> dict:
    """A study as the admin API and `coachlab study --format json` give it (schemas.StudyOut, StudyDetail)."""
    out = {"slug": study.slug, "kind": study.kind, "title": study.title, "status": study.status,
           "exclude_studies": list(study.exclude_studies or []), "created_at": study.created_at,
           "opened_at": study.opened_at, "closed_at": study.closed_at, "counts": counted.get(study.slug, {})}
    if detail:
        out |= {"protocol": study.protocol or {}, "facts": study.facts}
    return out


def described(*, session: Session, active_minutes: float, slug: str | None = None) -> list[dict] | dict:
    """Every study described (slug None), or the one with this slug in detail."""
    if slug is None:
        counted = counts(session=session, active_minutes=active_minutes)
        return [describe(s, counted) for s in list_studies(session=session)]
    study = get_study(session=session, slug=slug)
    return describe(study, counts(session=session, active_minutes=active_minutes, slug=slug), detail=True)


ACTIONS = {"create": create_study, "change": change_study, "copy": copy_study}


def audited(*, session: Session, action: str, study: Study, before: str | None, kwargs: dict, actor: str) -> None:
    """The audit log's entries for one of ACTIONS done (server.console.audit), in its transaction."""
    if action == "create":
        audit.record(session=session, actor=actor, action="create", study=study.slug, kind=study.kind)
    elif action == "copy":
        audit.record(session=session, actor=actor, action="copy", study=kwargs["slug"], to=study.slug)
        audit.record(session=session, actor=actor, action="create", study=study.slug, kind=study.kind,
                     copy_of=kwargs["slug"])
    else:
        audit.record_change(session=session, actor=actor, slug=study.slug, before=before,
                            body={k: v for k, v in kwargs.items() if k != "slug" and v is not None})


def on_database(database_url: str, action: str, *, active_minutes: float = 30.0, **kwargs) -> list[dict] | dict:
    """One study command on a database (migrated first, as `coachlab serve` does), in one transaction:
    "list", "show" (slug=) or an ACTIONS name with its arguments; the result described. StudyError on bad input."""
    engine = make_engine(database_url)
    try:
        upgrade(engine)
        with make_session_factory(engine)() as session, session.begin():
            if action == "list":
                return described(session=session, active_minutes=active_minutes)
            if action == "show":
                return described(session=session, active_minutes=active_minutes, slug=kwargs["slug"])
            before = get_study(session=session, slug=kwargs["slug"]).status if action == "change" else None
            study = ACTIONS[action](session=session, **kwargs)
            session.flush()
            audited(session=session, action=action, study=study, before=before, kwargs=kwargs, actor=audit.cli_actor())
            return describe(study, counts(session=session, active_minutes=active_minutes, slug=study.slug), detail=True)
    finally:
        engine.dispose()
