"""A report as files: its page in Markdown, JSON and HTML, its figure as PNG and SVG, and a section after it.

A `Page` holds the renderers that `analysis` gives for one report, bound to its numbers
(`functools.partial`), and draws its figure only when a format needs it."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from server.reports.sources import ReportError

FORMATS = ("md", "json", "html")


@dataclass(frozen=True)
class Page:
    """One report's renderings and its figure."""

    markdown: Callable[[], str]
    json: Callable[[], dict]
    html: Callable[..., str]
    """html(figure_png, extra): the page with its figure inline and `extra` HTML at its end."""
    figure: Callable[[], object] | None
    """Draws the figure (matplotlib); None: the page has none."""
    stem: str
    """The figure's file name without its suffix."""


@dataclass(frozen=True)
class Section:
    """A section after a report's page (the feedback or press models), under `key` in the JSON."""

    key: str
    markdown: Callable[[], str]
    json: Callable[[], dict]
    html: Callable[[bytes | None], str]
    """html(figure_png): the section with its figure inline."""
    figure: Callable[[], object] | None
    stem: str


@dataclass(frozen=True)
class Written:
    """What a report gave: the text in the asked format, and the files written (none without a folder)."""

    text: str
    files: tuple[str, ...]


def _png(draw: Callable[[], object] | None, out: Path | None, stem: str, files: list[str]) -> bytes | None:
    from analysis.plots import figure_bytes, save_figure

    if draw is None:
        return None
    fig = draw()
    if out is None:
        return figure_bytes(fig, "png")
    try:
        png = save_figure(fig, out, stem)[0].read_bytes()
    except OSError as exc:
        raise ReportError(f"cannot write to {out}: {exc.strerror}") from None
    files += [f"{stem}.png", f"{stem}.svg"]
    return png


def write_report(page: Page, *, fmt: str, out: str | None, section: Section | None = None) -> Written:
    """The report in `fmt` and, with `out`, every format and the figures written into that folder."""
    folder = Path(out) if out else None
    files: list[str] = []
    figures_needed = folder is not None or fmt == "html"
    png = _png(page.figure, folder, page.stem, files) if figures_needed else None
    section_png = _png(section.figure, folder, section.stem, files) if figures_needed and section else None
    rendered = {
        "md": lambda: page.markdown() + ("\n" + section.markdown() if section else ""),
        "json": lambda: json.dumps({**page.json(), **({section.key: section.json()} if section else {})},
                                   indent=2, allow_nan=False) + "\n",
        "html": lambda: page.html(png, section.html(section_png) if section else ""),
    }
    if folder is not None:
        try:
            for name in FORMATS:
                (folder / f"report.{name}").write_text(rendered[name](), encoding="utf-8")
        except OSError as exc:
            raise ReportError(f"cannot write to {folder}: {exc.strerror}") from None
        files = [f"report.{name}" for name in FORMATS] + files
    return Written(rendered[fmt](), tuple(files))
