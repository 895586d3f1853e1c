"""Who a researcher is: the admin token, or a collaborator token that sees only the studies it was made for.

A collaborator token reads `ct.ID.SECRET`: ID (8 hex characters) is public, it names the token in
`coachlab token list / revoke` and the audit log; SECRET is 256 random bits (43 URL-safe characters).
Only SHA-256 of the secret is stored; the row is found by its ID and the secret's hash compared with
`secrets.compare_digest`, so the comparison takes the same time wherever a wrong secret differs.
A revoked token, a wrong secret, a participant's or a live session's token is no researcher (401).
A revocation holds from the next request on, and ends the token's open event streams and watch sockets
within RECHECK_S.
"""

from __future__ import annotations

import hashlib
import re
import secrets
from dataclasses import dataclass

from sqlalchemy import select
from sqlalchemy.orm import Session

from server.console.tables import CollaboratorToken
from server.core.db import utcnow
from server.core.errors import Forbidden, Invalid, NotFound
from server.studies.service import get_study

TOKEN_RE = re.compile(r"ct\.([0-9a-f]{8})\.([A-Za-z0-9_-]{43})")
SECRET_BYTES = 32
"""256 bits: the issue asks for at least 128."""
LABEL_MAX = 200
NOT_YOUR_STUDY = "this token may not see this study"
ADMIN_ACTION = "only the admin token may do this"
UNKNOWN_TOKEN = "no collaborator token has this id"
NO_STUDIES = "a collaborator token needs at least one study"
RECHECK_S = 5.0
"""How often an open event stream or watch socket of a collaborator asks whether its token was revoked."""


@dataclass(frozen=True)
class Researcher:
    """The bearer of a console request: the admin (every study) or a collaborator (theirs)."""

    role: str
    """"admin" or "collaborator"."""
    studies: tuple[str, ...] | None
    """The collaborator's studies; None for the admin: all of them."""
    token_id: str | None = None
    label: str = ""

    @property
    def actor(self) -> str:
        """Who, as the audit log writes it."""
        if self.role == "admin":
            return "admin"
        return f"collaborator {self.token_id}" + (f" ({self.label})" if self.label else "")

    def may_see(self, slug: str) -> bool:
        return self.studies is None or slug in self.studies

    def check(self, slug: str) -> None:
        """Forbidden (403) unless this researcher may see the study `slug`."""
        if not self.may_see(slug):
            raise Forbidden(NOT_YOUR_STUDY)

    def check_admin(self) -> None:
        if self.role != "admin":
            raise Forbidden(ADMIN_ACTION)


ADMIN = Researcher("admin", None)


def hash_secret(secret: str) -> str:
    return hashlib.sha256(secret.encode()).hexdigest()


def looks_like_token(token: str | None) -> bool:
    return token is not None and TOKEN_RE.fullmatch(token) is not None


def find(*, session: Session, token: str) -> Researcher | None:
    """The collaborator this token is (None: not a collaborator token, a wrong secret or a revoked one)."""
    match = TOKEN_RE.fullmatch(token)
    if match is None:
        return None
    token_id, secret = match.groups()
    row = session.get(CollaboratorToken, token_id)
    wanted = row.secret_hash if row is not None else "0" * 64  # compare all the same: no timing tells the id
    matched = secrets.compare_digest(hash_secret(secret), wanted)
    if row is None or not matched or row.revoked_at is not None:
        return None
    return Researcher("collaborator", tuple(row.studies), row.id, row.label)


def revoked(*, session: Session, researcher: Researcher) -> bool:
    """Whether this researcher's token was revoked since it was checked (the admin's never is): what an open
    event stream or watch socket asks every RECHECK_S."""
    if researcher.token_id is None:
        return False
    row = session.get(CollaboratorToken, researcher.token_id)
    return row is None or row.revoked_at is not None


def check_label(label: str | None) -> str:
    label = label or ""
    if len(label) > LABEL_MAX:
        raise Invalid(f"label: at most {LABEL_MAX} characters")
    return label


def create(*, session: Session, studies: list[str], label: str | None = None) -> tuple[CollaboratorToken, str]:
    """A new collaborator token for these (existing) studies: its row and the token, shown once."""
    wanted = list(dict.fromkeys(s for s in studies if s))
    if not wanted:
        raise Invalid(NO_STUDIES)
    for slug in wanted:
        get_study(session=session, slug=slug)  # NotFound for an unknown slug
    label = check_label(label)
    while session.get(CollaboratorToken, token_id := secrets.token_hex(4)) is not None:
        pass
    secret = secrets.token_urlsafe(SECRET_BYTES)
    row = CollaboratorToken(id=token_id, secret_hash=hash_secret(secret), studies=wanted, label=label,
                            created_at=utcnow(), revoked_at=None)
    session.add(row)
    session.flush()
    return row, f"ct.{token_id}.{secret}"


def listed(*, session: Session) -> list[CollaboratorToken]:
    return list(session.scalars(select(CollaboratorToken).order_by(CollaboratorToken.created_at, CollaboratorToken.id)))


def revoke(*, session: Session, token_id: str) -> tuple[CollaboratorToken, bool]:
    """Revoke the token (NotFound for an unknown id): (its row, whether it was revoked just now)."""
    row = session.get(CollaboratorToken, token_id) if isinstance(token_id, str) and len(token_id) <= 16 else None
    if row is None:
        raise NotFound(UNKNOWN_TOKEN)
    if row.revoked_at is not None:
        return row, False
    row.revoked_at = utcnow()
    return row, True


def describe(row: CollaboratorToken) -> dict:
    return {"id": row.id, "studies": list(row.studies), "label": row.label, "created_at": row.created_at,
            "revoked_at": row.revoked_at}
