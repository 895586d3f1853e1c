"""The press models on offline crowds of simulated trainers: which view each person is found to follow.

Each person trains a robot offline (tests.factories.synthetic_robot_export: the live store's
own sessions, every move an event, exported as `coachlab export` writes them), and then
`coachlab report --study robot --models` replays and judges every session as it would a real
export. Prints, per crowd, the best model of each person and the pooled test;
docs/robot-study.md quotes the output. Slow: about two seconds of CPU per simulated minute, twice.

    .venv/bin/python tests/bench/press_models.py --trainer advantage --people 10 --seconds 60
    .venv/bin/python tests/bench/press_models.py --trainer quality --delay 0.2,0.8
    .venv/bin/python tests/bench/press_models.py --trainer scripted --algorithm tamer
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the checkout, for the tests' own helpers
from server.cli import main as coachlab  # noqa: E402
from study.robot.press_judging import ModelTrainerConfig  # noqa: E402
from study.robot_study.crowd import Person  # noqa: E402
from tests.factories import synthetic_robot_export  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trainer", choices=("advantage", "quality", "scripted"), default="advantage",
                        help="a study.robot.press_judging trainer, or the robot crowd's scripted person")
    parser.add_argument("--algorithm", choices=("coach", "tamer"), default="coach")
    parser.add_argument("--people", type=int, default=10)
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--delay", default="0.2,0.2", help="the model trainer's reaction delay range, s")
    parser.add_argument("--seed", type=int, default=100, help="person k has seed SEED + k")
    parser.add_argument("--behavior", default="follow")
    args = parser.parse_args()
    delay = tuple(float(v) for v in args.delay.split(","))
    people = []
    for k in range(args.people):
        seed = args.seed + k
        trainer = (Person.draw(seed).trainer if args.trainer == "scripted"
                   else ModelTrainerConfig(args.trainer, delay=delay))
        people.append((f"{args.trainer}{k:02d}", args.algorithm, seed, trainer))
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder:
        synthetic_robot_export(folder, people, behavior=args.behavior, seconds=args.seconds, test_episodes=1)
        made = time.perf_counter()
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            code = coachlab(["report", "--study", "robot", "--csv", f"{folder}/robot_participants.csv", "--cohort",
                             "synthetic", "--models", "--format", "json"])
        if code:
            raise SystemExit(code)
    models = json.loads(out.getvalue())["models"]
    done = time.perf_counter()
    for p in models["per_participant"]:
        print(f"{p['participant_id']}: best {p['best']}, AIC(quality) - AIC(advantage) {p['evidence_advantage']:.1f}, "
              f"{p['presses']} presses on {p['decisions']} decisions")
    best = Counter(p["best"] for p in models["per_participant"])
    pooled = models["pooled_lrt"]
    fmt = lambda v: "NA" if v is None else f"{v:.3g}"  # noqa: E731
    timing = "" if args.trainer == "scripted" else f" (delay {args.delay} s)"
    print(f"{args.trainer} trainer{timing}, "
          f"{args.algorithm}, {args.people} x {args.seconds:g} s: best " + ", ".join(f"{m} {best[m]}" for m in
                                                                               ("quality", "advantage", "constant")))
    print(f"pooled: rho {fmt(pooled['rho'])} ({fmt(pooled['interval'][0])} to {fmt(pooled['interval'][1])}), "
          f"vs quality LR {fmt(pooled['statistic'])} p {fmt(pooled['pvalue'])}, vs advantage LR "
          f"{fmt(pooled['statistic_advantage'])} p {fmt(pooled['pvalue_advantage'])}, vs constant p "
          f"{fmt(pooled['pvalue_slope'])}, {pooled['participants']} in the test; left out {models['left_out'] or 'none'}")
    print(f"simulated and stored in {made - start:.0f} s, replayed and fitted in {done - made:.0f} s (wall)")


if __name__ == "__main__":
    main()
