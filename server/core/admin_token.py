"""The researchers' bearer token: from COACHLAB_ADMIN_TOKEN, or made once and kept on disk.

The file sits beside a SQLite database (`<name>.admin-token`), or in `data_dir` for a
server database (`./data/`, `/data` in Docker), readable by its owner only, so every
restart and worker agrees.
"""

from __future__ import annotations

import os
import secrets
from pathlib import Path

from server.core.config import ADMIN_TOKEN_MIN, Settings
from server.core.db import sqlite_path


class WeakAdminToken(ValueError):
    """A stored admin token shorter than ADMIN_TOKEN_MIN characters."""


def token_file(settings: Settings) -> Path:
    db = sqlite_path(settings.database_url)
    return db.with_name(db.name + ".admin-token") if db is not None else settings.data_dir / "admin-token"


def resolve_admin_token(settings: Settings) -> tuple[str, Path | None]:
    """The token, and the file it lives in (None when it came from the environment)."""
    if settings.admin_token:
        return settings.admin_token, None
    path = token_file(settings)
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(fd, "w") as f:
            f.write(secrets.token_urlsafe(24) + "\n")
    token = path.read_text().strip()
    if len(token) < ADMIN_TOKEN_MIN:
        raise WeakAdminToken(f"the admin token in {path} is shorter than {ADMIN_TOKEN_MIN} characters: "
                             "delete the file to have a new one made")
    return token, path
