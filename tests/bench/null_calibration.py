"""The pooled test of policy dependence on 16 crowds without it: asymptotic and bootstrap-corrected.

Prints, per crowd (seeds 100-115, 90 simulated policy-independent participants each), the
likelihood-ratio statistic and its asymptotic p, and where that rejects at .05, the
bootstrap null's mean and the corrected p (docs/models-and-power.md quotes the output).
Slow: each replicate refits the whole crowd.

    .venv/bin/python tests/bench/null_calibration.py [--reps 9]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the checkout, for the tests' own helpers
from analysis.dog.feedback_models import (  # noqa: E402
    AnswerStack,
    calibrate_lrt,
    fit_model,
    pooled_lrt,
)
from tests.analysis.dog.test_feedback_models import _crowd  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=9)
    args = parser.parse_args()
    rejected = {"asymptotic": 0, "corrected": 0}
    seeds = range(100, 116)
    for seed in seeds:
        people = _crowd("policy-independent", 90, seed)
        crowd = AnswerStack(people)
        task = fit_model(crowd, "task")
        observed = pooled_lrt(crowd, task)
        line = f"seed {seed}: LR {observed.statistic:.2f} p {observed.pvalue:.3f}"
        if observed.pvalue < 0.05:  # a correction only raises p when the null mean is above 1
            rejected["asymptotic"] += 1
            cal = calibrate_lrt(people, task, observed, args.reps)
            rejected["corrected"] += cal.pvalue < 0.05
            line += f" -> null mean {cal.null_mean:.2f}, corrected LR {cal.statistic:.2f}, p {cal.pvalue:.3f}"
        print(line, flush=True)
    print(f"rejected at .05 of {len(seeds)}: asymptotic {rejected['asymptotic']}, corrected {rejected['corrected']}")


if __name__ == "__main__":
    main()
