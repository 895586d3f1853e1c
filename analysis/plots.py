"""The paper's Figure 2 (per condition a box plot with every response drawn over it), and the robot
study's figure (training curves by algorithm beside the final scores over box plots).

Uses matplotlib's object API with the Agg canvas (no pyplot, no global state,
no display). Jitter comes from an injected Generator so the figure is
reproducible; SVG output is made deterministic too (fixed hash salt, no date).
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Mapping, Sequence

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

SLIDER_TICKS = {-50: "-50\nshock", -25: "-25\nscold", 0: "0\nnothing", 25: "+25\npraise", 50: "+50\ntreat"}
COLOURS = {"improving": "#1b9e77", "steady": "#7570b3", "degrading": "#d95f02", "coach": "#1f5fbf", "tamer": "#c0392b"}
LABELS = {"coach": "COACH", "tamer": "TAMER"}


def feedback_figure(
    values: Mapping[str, Sequence[float]],
    *,
    rng: np.random.Generator,
    title: str = "Feedback on the first step of the final episode",
    jitter: float = 0.12,
) -> Figure:
    """Box plots (quartiles, 1.5 IQR whiskers) in the order of `values`, points jittered in x."""
    names = list(values)
    data = [np.asarray(values[n], dtype=float) for n in names]
    fig = Figure(figsize=(6.4, 4.8), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.axhline(0, color="#999", linewidth=0.8, zorder=0)
    _box_points(ax, names, data, rng, jitter)
    ax.set_yticks(list(SLIDER_TICKS), list(SLIDER_TICKS.values()), fontsize=8)
    ax.set_ylim(-55, 55)
    ax.set_ylabel("Feedback")
    ax.set_title(title)
    ax.grid(axis="y", color="#eee")
    return fig


def _box_points(ax, names: list[str], data: list[np.ndarray], rng: np.random.Generator, jitter: float) -> None:
    """Box plots (quartiles, 1.5 IQR whiskers) at 1..k with every value jittered over them, n under each name."""
    positions = np.arange(1, len(names) + 1)
    ax.boxplot(data, positions=positions, widths=0.5, showfliers=False,
               medianprops={"color": "black", "linewidth": 1.5},
               boxprops={"color": "#444"}, whiskerprops={"color": "#444"}, capprops={"color": "#444"})
    for pos, name, x in zip(positions, names, data):
        xs = pos + rng.uniform(-jitter, jitter, size=x.size)
        ax.scatter(xs, x, s=18, alpha=0.7, color=COLOURS.get(name, "#555"),
                   edgecolor="white", linewidth=0.4, zorder=3)
    ax.set_xticks(positions, [f"{LABELS.get(n, n)}\n(n = {x.size})" for n, x in zip(names, data)])
    ax.set_xlim(0.4, len(names) + 0.6)


def robot_figure(curves: Mapping[str, Sequence[dict]], scores: Mapping[str, Sequence[float]], *,
                 rng: np.random.Generator, title: str) -> Figure:
    """The robot study's figure: left, each algorithm's training curve (the probe-set success share,
    median line and quartile band over participants, against training time); right, the final
    test scores as points over box plots. `curves[a]`: [{"t", "median", "q1", "q3"}, ...]."""
    fig = Figure(figsize=(9.6, 4.4), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    left, right = fig.subplots(1, 2, width_ratios=(1.6, 1))
    for name, points in curves.items():
        if not points:
            continue
        t = [p["t"] for p in points]
        colour = COLOURS.get(name, "#555")
        left.fill_between(t, [p["q1"] for p in points], [p["q3"] for p in points], color=colour, alpha=0.2, linewidth=0)
        left.plot(t, [p["median"] for p in points], color=colour, linewidth=2, label=f"{LABELS.get(name, name)} (median)")
    left.set_xlabel("Training time (simulated s, pauses not counted)")
    left.set_ylabel("Success share on the probe set")
    left.set_ylim(-0.03, 1.03)
    left.set_title("Training curves (median, quartile band)")
    left.grid(color="#eee")
    if any(curves.values()):
        left.legend(loc="upper left", frameon=False)
    else:
        left.text(0.5, 0.5, "no training curves measured yet", ha="center", va="center", transform=left.transAxes)
    names = list(scores)
    _box_points(right, names, [np.asarray(scores[n], dtype=float) for n in names], rng, 0.12)
    right.set_ylim(-0.03, 1.03)
    right.set_ylabel("Final test score (share of test episodes done)")
    right.set_title("Final scores")
    right.grid(axis="y", color="#eee")
    fig.suptitle(title)
    return fig


def figure_bytes(fig: Figure, fmt: str) -> bytes:
    """PNG or SVG bytes; SVG without a date and with a fixed id salt."""
    buffer = io.BytesIO()
    with matplotlib.rc_context({"svg.hashsalt": "coachlab", "svg.fonttype": "none"}):
        fig.savefig(buffer, format=fmt, dpi=150 if fmt == "png" else None,
                    metadata={"Date": None} if fmt == "svg" else None)
    return buffer.getvalue()


def save_figure(fig: Figure, out_dir: str | Path, stem: str = "feedback_first_step") -> tuple[Path, Path]:
    """Write `<stem>.png` and `<stem>.svg` into `out_dir`; return both paths.

    SVG first: a PNG render at another dpi nudges constrained layout by a rounding
    error, which would change the SVG's clip-path ids from run to run.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    png, svg = out / f"{stem}.png", out / f"{stem}.svg"
    svg.write_bytes(figure_bytes(fig, "svg"))
    png.write_bytes(figure_bytes(fig, "png"))
    return png, svg


def power_figure(sizes, *, title: str = "Power of the planned tests") -> Figure:
    """Rejection share against sample size, one line per test (`analysis.dog.power.PowerAtSize` list),
    with the 80 % and 90 % marks and 95 % Monte Carlo bands."""
    n = np.array([s.participants for s in sizes])
    curves = {"Kruskal-Wallis": [s.kruskal_wallis for s in sizes]}
    curves |= {f"Wilcoxon {c}": [s.wilcoxon[c] for s in sizes] for c in sizes[0].wilcoxon}
    curves |= {f"{p} (Bonferroni)": [s.pairwise[p] for s in sizes] for p in sizes[0].pairwise}
    fig = Figure(figsize=(8.0, 4.6), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    for target in (0.8, 0.9):
        ax.axhline(target, color="#bbb", linewidth=0.8, linestyle="--", zorder=0)
        ax.annotate(f"{target:.0%}", (n.min(), target), xytext=(2, 2), textcoords="offset points",
                    va="bottom", fontsize=8, color="#777")
    for i, (label, power) in enumerate(curves.items()):
        p = np.asarray(power)
        band = 1.96 * np.sqrt(p * (1 - p) / sizes[0].reps)
        headline = i == 0
        line, = ax.plot(n, p, marker="o", markersize=4, linewidth=2.4 if headline else 1.2,
                        color="black" if headline else None, linestyle="-" if i <= len(sizes[0].wilcoxon) else ":",
                        label=label, zorder=3 if headline else 2)
        ax.fill_between(n, np.clip(p - band, 0, 1), np.clip(p + band, 0, 1), color=line.get_color(), alpha=0.12)
    ax.set_xticks(n)
    ax.set_xlabel("Participants (all conditions)")
    ax.set_ylabel("Share of simulated studies that reject")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(title, fontsize=10, loc="left")
    ax.grid(color="#eee")
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.05, 0.5), frameon=False)
    return fig


def evidence_figure(conditions: Sequence[str], evidence: Sequence[float], *,
                    title: str = "Evidence for policy-dependent feedback, per participant",
                    ylabel: str = "AIC(task) - AIC(policy-dependent)",
                    above: str = "clearly policy-dependent above", below: str | None = None) -> Figure:
    """One bar per participant, sorted: by default AIC(task) - AIC(policy-dependent), coloured by
    condition; above +2 the policy-dependent model is clearly better, -2 is the floor (no gain at
    all). `below` (a label for -2) marks a difference of two models that neither contains."""
    order = np.argsort(evidence, kind="stable")
    values = np.asarray(evidence, dtype=float)[order]
    names = [conditions[i] for i in order]
    fig = Figure(figsize=(7.2, 4.0), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    x = np.arange(values.size)
    for name in sorted(set(names), key=lambda n: (list(COLOURS).index(n) if n in COLOURS else len(COLOURS), n)):
        pick = np.array([n == name for n in names])
        ax.bar(x[pick], values[pick], width=0.85, color=COLOURS.get(name, "#555"), label=LABELS.get(name, name))
    ax.axhline(2, color="#444", linewidth=0.8, linestyle="--")
    ax.axhline(0, color="#999", linewidth=0.8)
    # sorted bars leave the top left and the bottom right empty: each line's label goes there
    label = {"textcoords": "offset points", "fontsize": 7, "color": "#444",
             "bbox": {"facecolor": "white", "edgecolor": "none", "alpha": 0.8, "pad": 1}}
    ax.annotate(above, (-0.8, 2), xytext=(2, 3), **label)
    if below is not None:
        ax.axhline(-2, color="#444", linewidth=0.8, linestyle="--")
        ax.annotate(below, (values.size - 0.2, -2), xytext=(-2, -10), ha="right", **label)
    ax.set_xlim(-0.8, values.size - 0.2)
    ax.set_xticks([])
    ax.set_xlabel(f"Participants, sorted (N = {values.size})")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=8, frameon=False)
    ax.grid(axis="y", color="#eee")
    ax.set_axisbelow(True)
    return fig
