"""Domain errors the services raise; `main` turns each into `{"detail": ...}` JSON.

The detail strings are part of the public API: clients and tests match on them.
"""


class StudyError(Exception):
    status_code = 400
    headers: dict[str, str] = {}

    def __init__(self, detail: str):
        super().__init__(detail)
        self.detail = detail


class Unauthorized(StudyError):
    status_code = 401


class Forbidden(StudyError):
    status_code = 403


class Invalid(StudyError):
    status_code = 422


class Conflict(StudyError):
    status_code = 409


class NotFound(StudyError):
    status_code = 404


RETRY_AFTER_S = 2
"""What a 503 asks the client to wait before trying again (the page adds jitter)."""


class Unavailable(StudyError):
    """Overloaded, or the database cannot take the request now: try again later."""

    status_code = 503
    headers = {"Retry-After": str(RETRY_AFTER_S)}


ALREADY_PARTICIPATED = "already participated"
OTHER_VALUE = "response already recorded with another value"
NOT_CURRENT = "not the current trial"
STUDY_DONE = "study already completed"
BAD_TOKEN = "missing or invalid token"
OTHER_PARTICIPANT = "token belongs to another participant"
OTHER_STUDY = "token belongs to the other study's participant"
ADMIN_ONLY = "admin token required"
NO_FACTS = "no study facts stored yet"
NO_CHECK = "this study has no comprehension check"
NO_QUESTIONNAIRE = "this study has no questionnaire"
NOT_CURRENT_ATTEMPT = "not the next attempt"
OTHER_ANSWERS = "already answered with other answers"
TRIALS_FIRST = "the questionnaire comes after the last trial"
WEAK_TOKEN = "a new participant's token must be 32 to 128 random URL-safe characters"
OVERLOADED = "server busy: retry after Retry-After seconds"
DB_UNAVAILABLE = "database unavailable: retry after Retry-After seconds"
INTERNAL = "internal server error"
TOO_LARGE = "request body over 64 KB"
DB_FILE_GONE = "the database file was deleted or replaced while serving: restore it from a backup and restart"
DB_READ_ONLY = "the database file is not writable"
BAD_BODY = "There was an error parsing the body"


OPTIONAL_BEARER = {"security": [{}, {"HTTPBearer": []}]}
"""OpenAPI for a route where the bearer token is optional (registration: a page-made token, or none)."""


def documented(*errors: tuple[int, str]) -> dict:
    """OpenAPI `responses=` entries listing the stable details a route can answer with."""
    out: dict[int, dict] = {}
    for status, detail in errors:
        entry = out.setdefault(status, {"description": "", "content": {"application/json": {"example": {"detail": detail}}}})
        entry["description"] = " | ".join(filter(None, [entry["description"], f'"{detail}"']))
    return out
