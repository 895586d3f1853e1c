"""One way to write numbers and tables for every report: Markdown, HTML and JSON.

The dog study's, the robot study's and the live sessions' reports (analysis.dog.report,
analysis.robot_study.report, analysis.live.press_models_report) and the model sections
build `Table`s and finding lines; this module writes them. Numbers follow the paper's
style (9.8, 24, p < .05); JSON has no NaN or infinity, so a number that is not finite
is written as null (`json_number`), in every report.
"""

from __future__ import annotations

import base64
import html
import math
from dataclasses import dataclass


def json_number(value: float | None) -> float | None:
    """JSON has no NaN or infinity: a number that is not finite (or not computed) is null."""
    return None if value is None or not math.isfinite(value) else float(value)


def short(value: float, digits: int = 1) -> str:
    """9.8, 24, -23.5: the paper's way of writing descriptives."""
    if math.isnan(value):
        return "NA"
    text = f"{value:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def fixed(value: float | None, digits: int = 2) -> str:
    """A number to `digits` places; NA where not computable."""
    return "NA" if value is None or math.isnan(value) else f"{value:.{digits}f}"


def p_table(p: float) -> str:
    """A p-value in a table cell: .034, < .001."""
    if math.isnan(p):
        return "NA"
    return "< .001" if p < 0.001 else f"{p:.3f}".lstrip("0")


def p_text(p: float) -> str:
    """The paper's thresholds: p < .001, < .01, < .05, else the value."""
    if math.isnan(p):
        return "p not computable"
    for cut in (0.001, 0.01, 0.05):
        if p < cut:
            return f"p < {str(cut).lstrip('0')}"
    return f"p = {p:.2f}".replace("0.", ".", 1)


def rejects(p: float, alpha: float) -> bool:
    """Whether a test with p-value `p` rejects at level `alpha` (never for a p not computable)."""
    return not math.isnan(p) and p < alpha


def alpha_text(alpha: float) -> str:
    """A level as the paper writes it: .05."""
    return f"{alpha:g}".lstrip("0") if alpha < 1 else f"{alpha:g}"


@dataclass(frozen=True)
class Table:
    """One titled table of formatted cells; `words` are the columns of text, not numbers."""

    title: str
    head: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    words: tuple[str, ...] = ()


def md_table(t: Table) -> str:
    """One table in Markdown, without its title."""
    lines = ["| " + " | ".join(t.head) + " |", "|" + "|".join("---" for _ in t.head) + "|"]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in t.rows])


def markdown_page(title: str, who: str, parts: tuple[Table, ...], lines: list[str]) -> str:
    """A report in markdown: the title, who was analysed, the tables, then the findings (any report)."""
    out = [f"# {title}", who]
    for t in parts:
        out += [f"## {t.title}", md_table(t)]
    out += ["## Findings", "\n".join(f"- {line}" for line in lines)]
    return "\n\n".join(out) + "\n"


CSS = """body{font-family:system-ui,sans-serif;max-width:60rem;margin:2rem auto;padding:0 1rem;color:#222}
table{border-collapse:collapse;margin:0.5rem 0 1.5rem}th,td{border:1px solid #ccc;padding:0.3rem 0.6rem;text-align:right;white-space:nowrap}
th{background:#f3f3f3}.t{text-align:left}img{max-width:100%;height:auto}
li{margin:0.3rem 0}.who{color:#555}.scroll{overflow-x:auto}figure{margin:1rem 0}"""


def html_table(t: Table) -> str:
    """One table in HTML with its title; cells are escaped text."""
    def cell(tag: str, value: str, word: bool) -> str:
        return f'<{tag} class="t">{html.escape(value)}</{tag}>' if word else f"<{tag}>{html.escape(value)}</{tag}>"

    words = [h in t.words for h in t.head]
    head = "".join(cell("th", h, w) for h, w in zip(t.head, words))
    body = "".join("<tr>" + "".join(cell("td", v, w) for v, w in zip(r, words)) + "</tr>" for r in t.rows)
    return (f"<h2>{html.escape(t.title)}</h2><div class=\"scroll\"><table><thead><tr>{head}</tr></thead>"
            f"<tbody>{body}</tbody></table></div>")


def section_markdown(title: str, section_tables, findings_title: str, lines) -> str:
    """A models section in Markdown: its title, its tables, its findings as a list."""
    parts = [f"# {title}", *(f"## {t.title}\n\n{md_table(t)}" for t in section_tables),
             f"## {findings_title}", "\n".join(f"- {line}" for line in lines)]
    return "\n\n".join(parts) + "\n"


def section_html(title: str, section_tables, findings_title: str, lines,
                 figure_png: bytes | None = None, alt: str = "", caption: str = "") -> str:
    """The same section for the report page, with its figure inline (when there is one)."""
    return (f"<h1>{html.escape(title)}</h1>" + figure_html(figure_png, alt, caption)
            + "".join(html_table(t) for t in section_tables)
            + f"<h2>{html.escape(findings_title)}</h2><ul>{items_html(lines)}</ul>")


def figure_html(figure_png: bytes | None, alt: str, caption: str) -> str:
    """A PNG inline, with its alt text and caption ("" without a figure)."""
    if figure_png is None:
        return ""
    data = base64.b64encode(figure_png).decode("ascii")
    return (f'<figure><img alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>")


def items_html(lines) -> str:
    """Finding lines as the items of an HTML list."""
    return "".join(f"<li>{html.escape(line)}</li>" for line in lines)


def html_page(title: str, who: str, parts: tuple[Table, ...], lines: list[str], figure_png: bytes | None,
              alt: str, caption: str, extra: str = "") -> str:
    """A report as one self-contained HTML page, the figure inline (any report); `extra` ends the page."""
    e = html.escape
    figure, items = figure_html(figure_png, alt, caption), items_html(lines)
    return (f'<!doctype html><html lang="en"><head><meta charset="utf-8">'
            f'<meta name="viewport" content="width=device-width, initial-scale=1">'
            f"<title>{e(title)}</title><style>{CSS}</style></head><body>"
            f'<h1>{e(title)}</h1><p class="who">{e(who)}</p>{figure}'
            + "".join(html_table(t) for t in parts)
            + (f"<h2>Findings</h2><ul>{items}</ul>" if lines else "") + f"{extra}</body></html>\n")
