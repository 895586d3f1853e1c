"""analysis reads exported data only: it never imports study or server (the house's one direction)."""

import ast
from pathlib import Path

import analysis

FORBIDDEN = ("study", "server")


def _imported(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def test_analysis_imports_neither_study_nor_server():
    files = sorted(Path(analysis.__file__).parent.glob("*.py"))
    assert len(files) >= 5  # __init__, load, stats, report, plots
    offenders = {f.name: sorted(_imported(f) & set(FORBIDDEN)) for f in files if _imported(f) & set(FORBIDDEN)}
    assert offenders == {}
