"""Issue 28's figures: every person-like profile x (live COACH, TAMER, paper COACH, authors COACH) x behaviour.

Each (reading, learner, profile) is one `coachlab robot table` (study.robot.experiments.table.table, the
same call as the command's), saved as JSON under --out as it finishes, so an interrupted sweep goes on from
where it stopped; then one markdown table: runs learned (mean success) per behaviour, and by how many runs a
cell misses issue 28's goal. docs/results.md quotes it.

    nice -n 10 .venv/bin/python tests/bench/people_tables.py [--seeds 10] [--first-seed 100] [--seconds 180]
        [--workers 2] [--out runs/people] [--only live/coach]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
from study.robot.experiments.table import table  # noqa: E402
from study.robot.people import PROFILES  # noqa: E402
from study.robot.trainers import BEHAVIORS  # noqa: E402

GOAL = {"follow": 9, "push-pull": 8, "hide": 7, "cylinder": 7, "alternate": 5}
"""Issue 28: runs out of 10 learned in 180 simulated s, for every profile."""
LEARNERS = (("live", "coach"), ("paper", "tamer"), ("paper", "coach"), ("authors", "coach"))
"""TAMER is the same under the paper and the live reading (the live reading's pieces are COACH's)."""


def sweep(seeds: int, first_seed: int, seconds: float, workers: int, out: Path, only=None) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    results = {}
    for reading, algorithm in LEARNERS:
        if only and f"{reading}/{algorithm}" not in only:
            continue
        for profile in PROFILES:
            path = out / f"{reading}-{algorithm}-{profile}-{first_seed}-{seeds}-{seconds:g}.json"
            if not path.exists():
                r = table(seeds=seeds, seconds=seconds, workers=workers, algorithms=(algorithm,),
                          first_seed=first_seed, reading=reading, person=profile, unlearning_runs=False,
                          ceiling_fit=False)
                path.write_text(json.dumps(r))
                print(f"{path.name}: {r['wall_seconds']} s", file=sys.stderr, flush=True)
            results[(reading, algorithm, profile)] = json.loads(path.read_text())
    return results


def markdown(results: dict, seeds: int) -> str:
    scale = seeds / 10
    head = "| learner (reading) | trainer | " + " | ".join(BEHAVIORS) + " |"
    lines = [head, "|---|---|" + "---|" * len(BEHAVIORS),
             "| goal | every profile | " + " | ".join(f"{GOAL[b] * scale:g}/{seeds}" for b in BEHAVIORS) + " |"]
    for (reading, algorithm, profile), r in results.items():
        cells = []
        for b in BEHAVIORS:
            c = r["summary"][f"{b}/{algorithm}"]
            short = GOAL[b] * scale - c["learned"]
            cells.append(f"{c['learned']}/{c['runs']} ({c['mean_success']:.2f})"
                         + (f", {short:g} short" if short > 0 else ""))
        who = "TAMER" if algorithm == "tamer" else f"COACH ({reading})"
        lines.append(f"| {who} | {profile} | " + " | ".join(cells) + " |")
    wall = sum(r["wall_seconds"] for r in results.values())
    return "\n".join(lines + ["", f"wall time {wall:.0f} s"])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--first-seed", type=int, default=100)
    p.add_argument("--seconds", type=float, default=180.0)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", type=Path, default=ROOT / "runs" / "people")
    p.add_argument("--only", action="append", help="reading/algorithm, repeatable: live/coach, paper/tamer, ...")
    a = p.parse_args(argv)
    results = sweep(a.seeds, a.first_seed, a.seconds, a.workers, a.out, a.only)
    print(markdown(results, a.seeds))
    return 0


if __name__ == "__main__":
    sys.exit(main())
