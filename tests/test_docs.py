"""The README and docs/ stay usable: every relative link resolves, every command shown exists."""

import re
import shlex
from pathlib import Path

import pytest

from server.cli import build_parser

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
LINK = re.compile(r"\]\(([^)\s]+)\)")


def relative_links(page: Path) -> list[str]:
    return [t for t in LINK.findall(page.read_text(encoding="utf-8")) if not re.match(r"[a-z]+:|#", t)]


@pytest.mark.parametrize("page", PAGES, ids=[str(p.relative_to(ROOT)) for p in PAGES])
def test_every_relative_link_resolves(page):
    missing = [t for t in relative_links(page) if not (page.parent / t.split("#")[0]).exists()]
    assert missing == []


def subcommands(parser) -> dict:
    """{name: its own subcommands} for the parser's subcommand tree."""
    actions = [a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction"]
    return {name: subcommands(p) for a in actions for name, p in a.choices.items()}


def shown_commands(text: str) -> list[list[str]]:
    """Every `coachlab ...` the text shows, in code blocks and inline code, as words."""
    spans = re.findall(r"```(?:sh)?\n(.*?)```", text, re.S) + re.findall(r"`([^`\n]*coachlab [^`\n]*)`", text)
    commands = []
    for span in spans:
        for line in span.splitlines():
            for m in re.finditer(r"(?:^|[\s(])coachlab ([a-z][\w-]*(?: [a-z][\w-]*)?)", line.split("#")[0]):
                commands.append(shlex.split(m.group(1)))
    return commands


def test_every_command_the_readme_shows_exists():
    tree = subcommands(build_parser())
    shown = shown_commands((ROOT / "README.md").read_text(encoding="utf-8"))
    assert len(shown) >= 8
    for words in shown:
        assert words[0] in tree, f"coachlab {words[0]} is not a command"
        sub = tree[words[0]]
        if sub and len(words) > 1 and not words[1].startswith("-"):
            assert words[1] in sub, f"coachlab {' '.join(words)} is not a command"


def test_the_checker_catches_a_missing_command_and_link(tmp_path):
    assert ["robot", "dance"] in shown_commands("```sh\ncoachlab robot dance\n```")
    page = tmp_path / "p.md"
    page.write_text("[gone](nowhere.md) [web](https://example.org)")
    assert relative_links(page) == ["nowhere.md"]
