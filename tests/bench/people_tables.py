"""Issue 28's figures: every person-like profile x (live COACH, TAMER, paper COACH, authors COACH) x behaviour.

Each (reading, learner, profile) is one `coachlab robot table` (study.robot.experiments.table.table, the
same call as the command's), saved as JSON under --out as it finishes; a sweep runs only the seeds no earlier
file there holds (a run depends on its own seed, not on the table it ran in), so an interrupted or shorter
sweep is gone on from; then one markdown table: runs learned (mean success) per behaviour, and by how many runs a
cell misses issue 28's goal. docs/results.md quotes it.

    nice -n 10 .venv/bin/python tests/bench/people_tables.py [--seeds 10] [--first-seed 100] [--seconds 180]
        [--workers 2] [--out runs/people] [--only live/coach]
    .venv/bin/python tests/bench/people_tables.py --ablation A.json B.json ...

--ablation prints one ablation table (study.robot.experiments.table.format_ablation) of the seeds of
several `coachlab robot table --ablation --format json` outputs of the same settings on consecutive seeds:
the table the same command prints for all of those seeds at once.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
from study.robot.experiments.table import table  # noqa: E402
from study.robot.people import PROFILES  # noqa: E402
from study.robot.readings import pieces, settings_of  # noqa: E402
from study.robot.trainers import BEHAVIORS  # noqa: E402

GOAL = {"follow": 9, "push-pull": 8, "hide": 7, "cylinder": 7, "alternate": 5}
"""Issue 28: runs out of 10 learned in 180 simulated s, for every profile."""
LEARNERS = (("live", "coach"), ("paper", "tamer"), ("paper", "coach"), ("authors", "coach"))
"""TAMER is the same under the paper and the live reading (the live reading's pieces are COACH's)."""


def _summary(runs: list[dict], algorithm: str) -> dict:
    return {f"{b}/{algorithm}": {"mean_success": float(np.mean([r["success"] for r in rs])),
                                 "learned": sum(r["learned"] for r in rs), "runs": len(rs)}
            for b in BEHAVIORS if (rs := [r for r in runs if r["behavior"] == b])}


def one(reading: str, algorithm: str, profile: str, seeds: int, first_seed: int, seconds: float, workers: int,
        out: Path) -> dict:
    """The table of one (reading, learner, profile): the runs of earlier sweeps' files in `out` for the same
    settings are taken as they are (a run depends on its own seed only), the missing seeds are run and saved."""
    stem = f"{reading}-{algorithm}-{profile}-"
    have: dict[int, list[dict]] = {}
    wall = 0.0
    settings = json.loads(json.dumps(settings_of(pieces(reading))))  # as a file holds them
    now = (profile, reading, seconds, {algorithm: settings[algorithm]}, settings["robot"])
    for path in sorted(out.glob(f"{stem}*-{seconds:g}.json")):  # not a file of the reading before a change of it
        r = json.loads(path.read_text())
        if (r["person"], r["reading"], r["seconds"], r["agent_configs"], r["robot_config"]) == now:
            wall += r["wall_seconds"]
            for run in r["runs"]:
                have.setdefault(run["seed"], []).append(run)
    missing = [s for s in range(first_seed, first_seed + seeds) if s not in have]
    while missing:  # one table per run of consecutive missing seeds
        start = missing[0]
        n = next((i for i, s in enumerate(missing) if s != start + i), len(missing))
        r = table(seeds=n, seconds=seconds, workers=workers, algorithms=(algorithm,), first_seed=start,
                  reading=reading, person=profile, unlearning_runs=False, ceiling_fit=False)
        path = out / f"{stem}{start}-{n}-{seconds:g}.json"
        path.write_text(json.dumps(r))
        print(f"{path.name}: {r['wall_seconds']} s", file=sys.stderr, flush=True)
        wall += r["wall_seconds"]
        for run in r["runs"]:
            have.setdefault(run["seed"], []).append(run)
        missing = missing[n:]
    runs = [run for s in range(first_seed, first_seed + seeds) for run in have[s]]
    return {"runs": runs, "summary": _summary(runs, algorithm), "wall_seconds": wall}


def sweep(seeds: int, first_seed: int, seconds: float, workers: int, out: Path, only=None) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    return {(reading, algorithm, profile): one(reading, algorithm, profile, seeds, first_seed, seconds, workers, out)
            for reading, algorithm in LEARNERS if not only or f"{reading}/{algorithm}" in only
            for profile in PROFILES}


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
                         + (f", {short:g} short" if short > 0 else ", met"))
        who = "TAMER" if algorithm == "tamer" else f"COACH ({reading})"
        lines.append(f"| {who} | {profile} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def merged_ablation(parts: list[dict]) -> dict:
    """One ablation result from parts on consecutive seeds (each variant's counts added, means weighted)."""
    parts = sorted(parts, key=lambda r: r["first_seed"])
    for a, b in zip(parts, parts[1:]):
        if b["first_seed"] != a["first_seed"] + a["seeds"]:
            raise SystemExit("people_tables.py: --ablation parts are not on consecutive seeds")
        if {k: v for k, v in a.items() if k not in ("variants", "seeds", "first_seed", "wall_seconds")} != \
                {k: v for k, v in b.items() if k not in ("variants", "seeds", "first_seed", "wall_seconds")}:
            raise SystemExit("people_tables.py: --ablation parts differ in their settings")
    out = {**parts[0], "seeds": sum(r["seeds"] for r in parts),
           "wall_seconds": round(sum(r["wall_seconds"] for r in parts), 1), "variants": []}
    for i, v in enumerate(parts[0]["variants"]):
        summary = {}
        for key in v["summary"]:
            cells = [r["variants"][i]["summary"][key] for r in parts]
            n = sum(c["runs"] for c in cells)
            summary[key] = {"runs": n, "learned": sum(c["learned"] for c in cells),
                            "mean_success": sum(c["mean_success"] * c["runs"] for c in cells) / n}
        out["variants"].append({**v, "summary": summary})
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--first-seed", type=int, default=100)
    p.add_argument("--seconds", type=float, default=180.0)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", type=Path, default=ROOT / "runs" / "people")
    p.add_argument("--only", action="append", help="reading/algorithm, repeatable: live/coach, paper/tamer, ...")
    p.add_argument("--ablation", nargs="+", type=Path, metavar="JSON", help="merge ablation outputs instead")
    a = p.parse_args(argv)
    if a.ablation:
        from study.robot.experiments.table import format_ablation

        print(format_ablation(merged_ablation([json.loads(f.read_text()) for f in a.ablation])))
        return 0
    results = sweep(a.seeds, a.first_seed, a.seconds, a.workers, a.out, a.only)
    print(markdown(results, a.seeds))
    return 0


if __name__ == "__main__":
    sys.exit(main())
