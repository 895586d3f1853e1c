"""Domain errors the services raise; `main` turns each into `{"detail": ...}` JSON (`Problem`).

The detail strings are part of the public API: clients and tests match on them.
"""

from __future__ import annotations

from pydantic import BaseModel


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
OTHER_STUDY = "token belongs to another study's participant"
ADMIN_ONLY = "admin token required"
RESEARCHER_ONLY = "the admin token or a collaborator token required"
UNKNOWN_STUDY = "no study has this slug"
BAD_SLUG = "a study's slug is 1 to 64 lowercase letters, digits and hyphens, starting with a letter or digit"
DUPLICATE_SLUG = "a study with this slug exists already"
UNKNOWN_EXCLUSION = "exclude_studies names a study that does not exist"
BAD_TRANSITION = ("this status change is not allowed: draft -> open or closed, open -> paused or closed, "
                  "paused -> open or closed; a closed study stays closed")
PROTOCOL_FIXED = "a study's protocol is fixed once live participants have joined: copy it to a new study"
STUDY_NOT_STARTED = "this study has not started"
STUDY_PAUSED = "this study is paused: it takes no new participants for now"
STUDY_CLOSED = "this study is closed"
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


OPTIONAL_BEARER = {"security": [{}]}
"""OpenAPI for a route where the bearer token is optional (registration: a page-made token, or none):
FastAPI lists the bearer scheme, this adds the empty alternative."""


class FieldError(BaseModel):
    loc: list[str | int]
    msg: str
    type: str


class Problem(BaseModel):
    """Every error body: a stable sentence, or, for a body that fails validation (422), the fields at fault."""

    detail: str | list[FieldError]


PROBLEM = "#/components/schemas/Problem"
RETRY_AFTER = {"Retry-After": {"description": "Seconds to wait before sending the same request again.",
                               "required": True, "schema": {"type": "integer", "minimum": 0}}}


def documented(*errors: tuple[int, str]) -> dict:
    """OpenAPI `responses=` entries listing the stable details a route can answer with (a 503 says Retry-After).

    The body is always JSON, also on routes whose success is a CSV file, so the schema is given for
    `application/json` here rather than as FastAPI's `model` (which takes the route's media type)."""
    out: dict[int, dict] = {}
    for status, detail in errors:
        entry = out.setdefault(status, {"description": "", "content": {"application/json": {
            "schema": {"$ref": PROBLEM}, "example": {"detail": detail}}}, **({"headers": RETRY_AFTER} if status == 503 else {})})
        entry["description"] = " | ".join(filter(None, [entry["description"], f'"{detail}"']))
    return out


def described_errors(spec: dict) -> dict:
    """The OpenAPI document with `Problem` among its schemas and every 422 described as one: FastAPI
    describes the 422 of a route with a body as its HTTPValidationError (a list of fields), but a
    service may also refuse a well-formed body with a sentence (an incomplete comprehension check, a
    weak token). Idempotent."""
    schemas = spec.setdefault("components", {}).setdefault("schemas", {})
    problem = Problem.model_json_schema(ref_template="#/components/schemas/{model}")
    schemas.update(problem.pop("$defs", {}), Problem=problem)
    validation = "#/components/schemas/HTTPValidationError"
    for operation in (op for path in spec.get("paths", {}).values() for op in path.values()):
        for media in operation.get("responses", {}).get("422", {}).get("content", {}).values():
            if media.get("schema", {}).get("$ref") == validation:
                media["schema"] = {"$ref": PROBLEM}
    for unused in ("HTTPValidationError", "ValidationError"):
        schemas.pop(unused, None)
    return spec
