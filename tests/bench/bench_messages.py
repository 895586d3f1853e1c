"""The live socket's two encoders, on the frames and camera images a live session makes: CPU per call.

Drives two sessions (coach and tamer, `--ticks` decisions each, a press every 30, the
cylinder taken away a third of the way in, a pause of 100 decisions at two thirds) and keeps
every frame and the camera label map of one decision in six, as the driver sends them. Then
times what the driver's sender does per message (server/live/driver.py): `frame_json(frame)`
per frame, and `png_data_url(camera.render(labels))` per image. CPU time
(time.process_time), so a busy machine inflates the figures less than wall-clock time.

Each pass also prints two digests that must not change when an encoder does: of the frames
parsed back (json.loads, written again with sorted keys) and of the images decoded back to
pixels (Pillow), so an A/B run shows both checkouts write the same values and pixels.

It uses only the public API (frame_json, png_data_url, LiveSession), so `--against DIR`
times another checkout (DIR on PYTHONPATH, e.g. `git archive REV | tar -x -C DIR`) in turns
with this one: one pass of each per round in a fresh interpreter, each round starting with
the next one, medians over the rounds.

    .venv/bin/python tests/bench/bench_messages.py [--ticks 3000] [--rounds 9] [--against DIR ...]
"""

from __future__ import annotations

import argparse
import base64
import hashlib
import io
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

CAMERA_EVERY = 6  # server.live.driver.CAMERA_TICKS
HERE = Path(__file__).resolve()


def one_pass(ticks: int) -> dict:
    """Collect the messages, time both encoders once, digest what they wrote."""
    from PIL import Image

    from server.live.messages import frame_json, png_data_url
    from study.live import Event, LiveSession

    frames, images, camera = [], [], None
    for algorithm in ("coach", "tamer"):
        session = LiveSession(algorithm, seed=1)
        camera = session.env.camera
        presses = (1.0, 1.0, -1.0, 4.0)
        for k in range(ticks):
            events = [Event("feedback", value=presses[k // 30 % 4])] if k % 30 == 0 else []
            if k == ticks // 3:
                events.append(Event("remove_cylinder"))
            if k in (2 * ticks // 3, 2 * ticks // 3 + 100):
                events = [Event("pause" if k == 2 * ticks // 3 else "resume")]
            frames.append(session.tick(events))
            if k % CAMERA_EVERY == 0:
                images.append(session.env.labels)

    t0 = time.process_time()
    texts = [frame_json(f) for f in frames]
    t1 = time.process_time()
    urls = [png_data_url(camera.render(labels)) for labels in images]
    t2 = time.process_time()

    values = hashlib.sha256()
    for text in texts:
        values.update(json.dumps(json.loads(text), sort_keys=True).encode())
    pixels = hashlib.sha256()
    for url in urls:
        png = base64.b64decode(url.removeprefix("data:image/png;base64,"))
        pixels.update(Image.open(io.BytesIO(png)).convert("RGB").tobytes())
    return {"json_us": 1e6 * (t1 - t0) / len(frames), "png_us": 1e6 * (t2 - t1) / len(images),
            "frames": len(frames), "images": len(images),
            "json_chars": statistics.median(map(len, texts)), "png_chars": statistics.median(map(len, urls)),
            "values": values.hexdigest()[:16], "pixels": pixels.hexdigest()[:16],
            "code": str(Path(sys.modules[frame_json.__module__].__file__).parents[2])}


def run(path: Path, ticks: int) -> dict:
    """One pass in a fresh interpreter with `path` first on PYTHONPATH."""
    env = {**os.environ, "PYTHONPATH": str(path)}
    out = subprocess.run([sys.executable, str(HERE), "--one", "--ticks", str(ticks)], env=env, check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out)


def show(name: str, passes: list[dict]) -> None:
    last = passes[-1]
    print(f"  {name} ({last['code']}): frame_json {statistics.median(p['json_us'] for p in passes):.2f} us, "
          f"png_data_url {statistics.median(p['png_us'] for p in passes):.1f} us CPU per call (median of {len(passes)}); "
          f"{last['frames']} frames ({last['json_chars']:.0f} chars), {last['images']} images ({last['png_chars']:.0f} "
          f"chars); digests: values {last['values']}, pixels {last['pixels']}")
    json_us = ", ".join(f"{p['json_us']:.2f}" for p in passes)
    png_us = ", ".join(f"{p['png_us']:.1f}" for p in passes)
    print(f"    passes: frame_json {json_us}; png_data_url {png_us}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=3000, help="decisions per session (default 3000)")
    parser.add_argument("--rounds", type=int, default=9, help="passes of each checkout (default 9)")
    parser.add_argument("--against", type=Path, action="append", default=[],
                        help="another checkout, timed in turns with this one (may be given more than once)")
    parser.add_argument("--one", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        print(json.dumps(one_pass(args.ticks)))
        return
    load = Path("/proc/loadavg").read_text().split()[:3]
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    this = HERE.parents[2]
    sides = {"this": this} | {f"against {k + 1}": path.resolve() for k, path in enumerate(args.against)}
    names = list(sides)
    passes: dict[str, list[dict]] = {name: [] for name in names}
    for r in range(args.rounds):  # each round runs every checkout once, starting one further along
        for name in names[r % len(names):] + names[:r % len(names)]:
            passes[name].append(run(sides[name], args.ticks))
    end_load = Path("/proc/loadavg").read_text().split()[:3]
    print(f"{started}: {args.rounds} rounds, {args.ticks} ticks per session; load average {' '.join(load)} "
          f"at the start, {' '.join(end_load)} at the end")
    for name, got in passes.items():
        show(name, got)


if __name__ == "__main__":
    main()
