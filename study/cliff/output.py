"""What a cliff-world comparison leaves behind: steps.csv, summary.json, settings.json, the figure.

Kept apart from the experiment so that running it needs neither json files nor matplotlib,
and so that steps.csv is written by one function whose output is byte-for-byte a function
of the steps (the same seed gives the same file).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from study.cliff.run import CliffResult


def summarize(result: CliffResult) -> dict:
    """Per "<strategy>/<agent>": medians over runs and the shares of failing runs; plus cost.

    median_last10 is the median over runs of each run's median over its last 10 episodes;
    mean_last10 (all runs, last 10 episodes) is added because a median hides failing runs.
    """
    cap = result.settings.cap
    out: dict = {}
    for key, steps in result.steps.items():
        out[key] = {
            "median_first": float(np.median(steps[:, 0])),
            "median_last": float(np.median(steps[:, -1])),
            "median_last10": float(np.median(np.median(steps[:, -10:], axis=1))),
            "mean_last10": float(np.mean(steps[:, -10:])),
            "never_improved_frac": float(np.mean((steps >= cap).all(axis=1))),
            "fail_last_frac": float(np.mean(steps[:, -1] >= cap)),
        }
    out["elapsed_s"] = round(result.elapsed_s, 3)
    out["steps_simulated"] = result.steps_simulated
    return out


def write_results(result: CliffResult, out: Path) -> dict[str, Path]:
    """steps.csv, summary.json, settings.json and figure.png/.svg into `out`; returns their paths."""
    out.mkdir(parents=True, exist_ok=True)
    paths = {name: out / name for name in ("steps.csv", "summary.json", "settings.json", "figure.png", "figure.svg")}
    with open(paths["steps.csv"], "w", newline="\n") as fh:
        fh.write("strategy,agent,run,episode,steps\n")
        for key, steps in result.steps.items():
            strategy, agent = key.split("/")
            for run, row in enumerate(steps):
                fh.writelines(f"{strategy},{agent},{run},{ep},{n}\n" for ep, n in enumerate(row))
    paths["summary.json"].write_text(json.dumps(summarize(result), indent=2) + "\n")
    paths["settings.json"].write_text(json.dumps(dataclasses.asdict(result.settings), indent=2) + "\n")
    from study.cliff.plot import plot_medians  # matplotlib only when writing

    plot_medians(result, paths["figure.png"], paths["figure.svg"])
    return paths

