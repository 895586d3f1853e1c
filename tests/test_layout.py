"""The import rules the README's layout map states, checked over every module.

A change that makes the learning code, the environments or the analysis depend on the
web package (or on anything else the map forbids) fails here, not in review.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

# (package folder, what its modules must never import, why)
STUDIES = ("study.dog", "study.cliff", "study.robot", "study.robot_study", "study.live")
"""The studies' homes in study/ (the live sessions' loop counts as one: it is the TurtleBot's)."""


def _others(home: str, *allowed: str) -> tuple[str, ...]:
    return tuple(s for s in STUDIES if s != home and s not in allowed)


# (package folder, what its modules must never import, why)
RULES = [
    ("study", ("server",), "the learning code never imports the web package"),
    ("analysis", ("server", "study"), "the analysis reads exported data: no web package, no learner"),
    ("study/envs", ("study.agents",) + STUDIES, "a shared environment imports no agent and no study"),
    ("study/agents", STUDIES, "an update rule knows no study"),
    ("study/dog", _others("study.dog"), "the dog study uses shared code only"),
    ("study/cliff", _others("study.cliff"), "the cliff world uses shared code only"),
    ("study/robot", _others("study.robot", "study.live"), "the TurtleBot knows no crowd study"),
    ("study/live", _others("study.live", "study.robot"), "a live session is the TurtleBot's, in no study"),
    ("server/core", ("server.cli", "server.reports"), "the core serves requests: no command, no report"),
    ("server/dog", ("server.robot_study", "server.live", "server.cli", "server.reports"), "one feature folder per study"),
    ("server/live", ("server.dog", "server.robot_study", "server.cli", "server.reports"), "live sessions belong to no study"),
    ("server/robot_study", ("server.dog", "server.cli", "server.reports"), "one feature folder per study"),
    ("server/participants", ("server.dog", "server.robot_study", "server.live", "server.cli", "server.reports"),
     "what every study's participants share knows no study"),
]

def imported(path: Path) -> set[str]:
    """Dotted names a module imports (absolute imports only: the house uses no relative ones)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            assert node.level == 0, f"{path}: relative import"
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


def breaks(name: str, forbidden: str) -> bool:
    return name == forbidden or name.startswith(forbidden + ".")


@pytest.mark.parametrize("folder, forbidden, why", RULES, ids=[r[0] for r in RULES])
def test_import_rule(folder, forbidden, why):
    files = sorted((ROOT / folder).rglob("*.py"))
    assert files, f"{folder} has no modules"
    offenders = {str(f.relative_to(ROOT)): sorted(n for n in imported(f) if any(breaks(n, x) for x in forbidden))
                 for f in files}
    assert {f: names for f, names in offenders.items() if names} == {}, why


def test_the_rule_checker_sees_an_offence(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("from server.core.db import make_engine\nimport study.agents.coach\n")
    names = imported(bad)
    assert any(breaks(n, "server") for n in names) and any(breaks(n, "study.agents") for n in names)


def import_graph() -> dict[str, set[str]]:
    """Module -> the project's modules it imports anywhere in its text (imports inside functions too)."""
    modules = {}
    for top in ("study", "server", "analysis"):
        for path in (ROOT / top).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            modules[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return {name: {n for n in imported(path) if n in modules and n != name} for name, path in modules.items()}


def test_no_import_circle():
    """No module reaches itself again by following imports: each file is left once on every path."""
    graph, done, circles = import_graph(), set(), []

    def visit(name, path):
        for nxt in sorted(graph[name]):
            if nxt in path:
                circles.append(" -> ".join(path[path.index(nxt):] + [nxt]))
            elif nxt not in done:
                visit(nxt, path + [nxt])
        done.add(name)

    for name in sorted(graph):
        if name not in done:
            visit(name, [name])
    assert circles == []
