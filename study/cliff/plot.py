"""The cliff-world comparison's figure, after the paper's Figure 3 (matplotlib, Agg backend).

Three panels (task, action, improvement feedback), median steps to goal per episode on
a log axis, one line per learner in the paper's colours (Q-learning blue, TAMER red,
COACH yellow; COACH with a trace dashed green), and the shortest safe path for reference.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from study.cliff.run import CliffResult
from study.cliff.settings import parse_agent
from study.envs.grid import LAYOUTS

STYLE = {"q": ("tab:blue", "-"), "tamer": ("tab:red", "-"), "coach": ("goldenrod", "-")}
LABEL = {"q": "Q-learning", "tamer": "TAMER", "coach": "COACH"}


def plot_medians(result: CliffResult, *paths: Path) -> None:
    """The paper's Figure 3: median steps to goal per episode, log y, one panel per strategy."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    s = result.settings
    fig, axes = plt.subplots(1, len(s.strategies), figsize=(4.2 * len(s.strategies), 3.9),
                             sharey=True, squeeze=False, layout="constrained")
    episodes = np.arange(1, s.episodes + 1)
    layout = LAYOUTS[s.layout]
    optimum = layout.safe_distances()[layout.start]
    for ax, strategy in zip(axes[0], s.strategies):
        for agent in s.agents:
            kind, opts = parse_agent(agent)
            color, line = STYLE[kind]
            label = LABEL[kind]
            if kind == "coach":
                label += f" (λ={opts['lam']:g})"
                if opts["lam"] > 0:
                    color, line = "tab:green", "--"
            if kind == "tamer":
                label += f" ({opts.get('reading', s.tamer_reading)})"
            ax.plot(episodes, np.median(result.steps[f"{strategy}/{agent}"], axis=0),
                    color=color, linestyle=line, linewidth=1.6, label=label)
        ax.axhline(optimum, color="0.45", linestyle=":", linewidth=1.0, label=f"shortest safe path ({optimum})")
        ax.set_yscale("log")
        ax.set_title(f"{strategy.capitalize()} feedback")
        ax.set_xlabel("episode")
        ax.grid(True, which="both", alpha=0.25)
        ax.set_xlim(1, s.episodes)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    axes[0][0].set_ylabel(f"median steps to goal ({s.runs} runs)")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=8, frameon=False)
    for path in paths:
        fig.savefig(path, dpi=130)
    plt.close(fig)
