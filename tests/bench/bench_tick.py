"""The cost of one live session's tick, without a server: CPU time per decision and per frame sent.

Drives one LiveSession per configuration (coach and tamer, the paper's features and the
authors' tiles) for `--ticks` decisions with a +1/-1/+4 press every 30, and times
separately what the driver adds per frame it sends (server.live.messages: the frame's
JSON, and the camera PNG on one frame in six, as at the defaults). CPU time
(time.process_time), best of `--repeats`, so a busy machine inflates the figures less
than wall-clock time would; the load average is printed beside them. It uses only the
public LiveSession API, so the same script times an older checkout too.

    .venv/bin/python tests/bench/bench_tick.py [--ticks 3000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from server.live.messages import frame_json, png_data_url
from study.live import Event, LiveSession
from study.robot.turtlebot import RobotConfig

CAMERA_EVERY = 6  # server.live.driver.CAMERA_TICKS


def once(algorithm: str, features: str, ticks: int) -> tuple[float, float]:
    """(CPU seconds per tick, CPU seconds per frame sent) of one fresh session."""
    session = LiveSession(algorithm, seed=1, robot_config=RobotConfig(features=features))
    for _ in range(60):  # past the start: the learner's delay queue is full
        session.tick()
    presses = (1.0, 1.0, -1.0, 4.0)
    t0 = time.process_time()
    for k in range(ticks):
        frame = session.tick([Event("feedback", value=presses[k // 30 % 4])] if k % 30 == 0 else [])
    t1 = time.process_time()
    for k in range(ticks):
        frame_json(frame, png_data_url(session.env.image) if k % CAMERA_EVERY == 0 else None)
    t2 = time.process_time()
    return (t1 - t0) / ticks, (t2 - t1) / ticks


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=3000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    load = Path("/proc/loadavg").read_text().split()[:3]
    print(f"{Path(sys.modules[LiveSession.__module__].__file__).parents[2]}: {args.ticks} ticks, best of "
          f"{args.repeats}; load average {' '.join(load)}")
    for algorithm, features in (("coach", "paper"), ("tamer", "paper"), ("coach", "tiles"), ("tamer", "tiles")):
        tick, frame = min((once(algorithm, features, args.ticks) for _ in range(args.repeats)), key=sum)
        print(f"  {algorithm} {features}: tick {1e6 * tick:.0f} us CPU, frame sent {1e6 * frame:.0f} us "
              f"(JSON, and a PNG one time in {CAMERA_EVERY})")


if __name__ == "__main__":
    main()
