"""Settings dataclasses check themselves (in __post_init__) with these: a ValueError that names the field.

`settings_from` builds one from JSON-decoded values (a saved agent's config, a command's
--*-config flag), so that every caller refuses an unknown name and turns lists into tuples
the same way.
"""

from __future__ import annotations

import json
import math
from dataclasses import fields

__all__ = ["check_range", "check_choice", "check_flag", "check_pair", "settings_from", "overrides_from_json"]


def _plain(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else str(x)


def check_range(name: str, value, low: float, high: float = math.inf, *, above_low: bool = False,
                integer: bool = False) -> None:
    """Refuse a value that is not a finite number in [low, high] (or (low, high] with above_low)."""
    number = isinstance(value, int) if integer else isinstance(value, (int, float))
    ok = (number and not isinstance(value, bool) and math.isfinite(value)
          and (value > low if above_low else value >= low) and value <= high)
    if ok:
        return
    if above_low:
        bounds = f"more than {_plain(low)}" + (f" and at most {_plain(high)}" if high < math.inf else "")
    else:
        bounds = f"{_plain(low)}-{_plain(high)}" if high < math.inf else f"at least {_plain(low)}"
    raise ValueError(f"{name} must be {'an integer ' if integer else ''}{bounds}, not {value!r}")


def check_choice(name: str, value, choices) -> None:
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"unknown {name} {value!r}; known: {', '.join(choices)}")


def check_flag(name: str, value) -> None:
    if not isinstance(value, bool):
        raise ValueError(f"{name} must be true or false, not {value!r}")


def check_pair(name: str, value) -> None:
    if not (isinstance(value, tuple) and len(value) == 2):
        raise ValueError(f"{name} must be a pair of numbers, not {value!r}")


def settings_from(settings_class, values: dict):
    """settings_class(**values), refusing names it does not have; lists (from JSON) become tuples."""
    known = [f.name for f in fields(settings_class)]
    for name in values:
        if name not in known:
            raise ValueError(f"unknown setting {name!r}; known: {', '.join(known)}")
    return settings_class(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})


_JSON_TYPES = {dict: "object", list: "array", str: "string", bool: "boolean", int: "number", float: "number",
               type(None): "null"}


def _unique_keys(pairs) -> dict:
    keys = [k for k, _ in pairs]
    for k in keys:
        if keys.count(k) > 1:
            raise ValueError(f"setting {k!r} is given twice")
    return dict(pairs)


def overrides_from_json(text: str, settings_class) -> dict:
    """The settings a JSON object changes, each checked by `settings_class` (ValueError saying why)."""
    try:
        given = json.loads(text, object_pairs_hook=_unique_keys)
    except json.JSONDecodeError as e:
        raise ValueError(f"not JSON: {e.msg} at character {e.pos}") from None
    if not isinstance(given, dict):
        raise ValueError(f"must be a JSON object of settings, not a JSON {_JSON_TYPES[type(given)]}")
    try:
        built = settings_from(settings_class, given)
    except TypeError as e:
        raise ValueError(str(e)) from None
    return {name: getattr(built, name) for name in given}
