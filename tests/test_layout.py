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
    ("server/studies", ("server.live", "server.cli", "server.reports"),
     "the studies know their kinds' protocols and pages, no command or report"),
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


PACKAGES = ("server", "study", "analysis")


def modules() -> dict[str, Path]:
    """Every module of the three packages by its dotted name (a package by its own name)."""
    found = {}
    for top in PACKAGES:
        for path in sorted((ROOT / top).rglob("*.py")):
            name = ".".join(path.relative_to(ROOT).with_suffix("").parts)
            found[name.removesuffix(".__init__")] = path
    return found


def private_names_used(path: Path, ours: set[str]) -> list[str]:
    """`_name`s of another of our modules that `path` reaches: `from m import _x`, or `m._x` after `import m` /
    `from pkg import m`. Dunder names (`__version__`) are public."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    bound, used = {}, []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module in ours:
            for alias in node.names:
                full = f"{node.module}.{alias.name}"
                if full in ours:
                    bound[alias.asname or alias.name] = full
                elif alias.name.startswith("_") and not alias.name.startswith("__"):
                    used.append(full)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name in ours and alias.asname:
                    bound[alias.asname] = alias.name
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in bound
                and node.attr.startswith("_") and not node.attr.startswith("__")):
            used.append(f"{bound[node.value.id]}.{node.attr}")
    return sorted(set(used))


def test_no_module_uses_another_modules_private_name():
    """A name starting with `_` is its module's own; one another module needs is an API: make it public."""
    ours = set(modules())
    offenders = {str(p.relative_to(ROOT)): names for p in modules().values()
                 if (names := private_names_used(p, ours))}
    assert offenders == {}


def import_graph() -> dict[str, set[str]]:
    """Module -> the modules of ours it imports, at the top or inside a function alike."""
    ours = modules()
    graph = {}
    for name, path in ours.items():
        out = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module:
                for alias in node.names:
                    full = f"{node.module}.{alias.name}"
                    out.add(full if full in ours else node.module)
            elif isinstance(node, ast.Import):
                out.update(alias.name for alias in node.names)
        graph[name] = {m for m in out if m in ours and m != name}
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected groups of more than one module (Tarjan's algorithm, iteratively)."""
    index, low, stack, on_stack, found, counter = {}, {}, [], set(), [], 0
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                group = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    group.append(member)
                    if member == node:
                        break
                if len(group) > 1:
                    found.append(sorted(group))
    return found


def test_no_import_circle():
    """No module reaches itself through imports, not even through one made inside a function."""
    assert circles(import_graph()) == []


def test_the_checkers_see_a_private_name_and_a_circle(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("from analysis.load import _hidden\nfrom server.core import db\ndb._engine\n")
    assert private_names_used(bad, {"analysis.load", "server.core", "server.core.db"}) == [
        "analysis.load._hidden", "server.core.db._engine"]
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
