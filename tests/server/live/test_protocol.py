"""The socket's frame text (server.live.messages.frame_json, orjson) and camera PNG (png_data_url, written by hand):
valid JSON with the documented fields and rounding, and images that decode to the camera's pixels."""

from __future__ import annotations

import base64
import io
import json

import numpy as np
from PIL import Image

from server.live.messages import frame_json, png_data_url
from study.live import Event, Frame, LiveSession
from study.robot.camera import PALETTE
from study.robot.turtlebot import ACTIONS


def test_a_frame_is_the_documented_json_rounded_as_docs_live_md_says():
    frame = Frame(step=7, t=0.23149, robot=(0.123456, -1.0, -3.14159265), ball=None, cylinder=(1.0, -0.50004),
                  action=3, probs=(0.1, 0.20004, 0.3, 0.35, 0.04996), paused=False, mode="test")
    assert json.loads(frame_json(frame)) == {
        "type": "frame", "step": 7, "t": 0.231, "robot": {"x": 0.1235, "y": -1.0, "heading": -3.1416},
        "ball": None, "cylinder": {"x": 1.0, "y": -0.5}, "action": "rotate_ccw",
        "probs": [0.1, 0.2, 0.3, 0.35, 0.05], "paused": False, "mode": "test"}
    paused = Frame(step=0, t=0.0, robot=(0.0, 0.0, 0.0), ball=(0.5, 0.25), cylinder=None, action=None,
                   probs=(1.0, 0.0, 0.0, 0.0, 0.0), paused=True, mode="train")
    out = json.loads(frame_json(paused, "data:image/png;base64,iVBORw0KGgo="))
    assert out["action"] is None and out["paused"] is True and out["ball"] == {"x": 0.5, "y": 0.25}
    assert out["cylinder"] is None and out["camera"] == "data:image/png;base64,iVBORw0KGgo="
    as_numpy = Frame(step=np.int64(7), t=np.float64(0.23149), robot=tuple(np.array(frame.robot)), ball=None,
                     cylinder=tuple(np.array(frame.cylinder, np.float32).astype(float)), action=3,
                     probs=tuple(np.array(frame.probs)), paused=False, mode="test")
    assert frame_json(as_numpy) == frame_json(frame)  # numpy scalars are written as the same plain numbers


def test_a_session_s_frames_and_camera_image_decode_to_what_the_session_holds():
    session = LiveSession("tamer", seed=4)
    for _ in range(40):
        frame = session.tick()
    out = json.loads(frame_json(frame, png_data_url(session.env.image)))
    assert out["step"] == 40 and out["action"] in ("forward", "backward", "rotate_cw", "rotate_ccw", "nothing")
    assert abs(out["robot"]["x"] - frame.robot[0]) <= 5e-5 and abs(sum(out["probs"]) - 1.0) < 1e-3
    png = base64.b64decode(out["camera"].removeprefix("data:image/png;base64,"))
    image = Image.open(io.BytesIO(png)).convert("RGB")
    assert (image.size, image.mode) == ((80, 60), "RGB")
    assert image.tobytes() == PALETTE[session.env.labels].tobytes()  # the camera's colours, pixel for pixel


def documented(frame: Frame) -> dict:
    """A frame's JSON values as docs/live.md gives them: every number rounded as a Python float
    (`t` to the ms, the rest to 4 decimals), numpy scalars as plain numbers."""
    def xy(p):
        return None if p is None else {"x": round(float(p[0]), 4), "y": round(float(p[1]), 4)}
    x, y, heading = (round(float(v), 4) for v in frame.robot)
    return {"type": "frame", "step": int(frame.step), "t": round(float(frame.t), 3),
            "robot": {"x": x, "y": y, "heading": heading}, "ball": xy(frame.ball), "cylinder": xy(frame.cylinder),
            "action": None if frame.action is None else ACTIONS[frame.action],
            "probs": [round(float(p), 4) for p in frame.probs], "paused": bool(frame.paused), "mode": frame.mode}


def a_session_s_frames_and_images() -> tuple[list[Frame], list[np.ndarray]]:
    """What a live session sends: each frame, and one camera label map in six, through presses, the cylinder
    taken away, a pause and test mode."""
    session, frames, images = LiveSession("coach", seed=5), [], []
    for k in range(600):
        events = [Event("feedback", value=(1.0, -1.0, 4.0)[k // 30 % 3])] if k % 30 == 0 and k < 400 else []
        events += {100: [Event("remove_cylinder")], 200: [Event("pause")], 260: [Event("resume")],
                   400: [Event("mode", mode="test")], 500: [Event("remove_ball")]}.get(k, [])
        frames.append(session.tick(events))
        if k % 6 == 0:
            images.append(session.env.labels)
    return frames, images


def test_every_frame_of_a_session_parses_to_its_documented_values():
    frames, _ = a_session_s_frames_and_images()
    assert {f.paused for f in frames} == {True, False} and {f.mode for f in frames} == {"train", "test"}
    assert any(f.cylinder is None for f in frames) and any(f.ball is None for f in frames)
    for frame in frames:
        assert json.loads(frame_json(frame)) == documented(frame)
    as_numpy = [Frame(step=np.int64(f.step), t=np.float64(f.t), robot=tuple(np.array(f.robot)), ball=f.ball,
                      cylinder=f.cylinder, action=None if f.action is None else np.int64(f.action),
                      probs=tuple(np.array(f.probs, np.float32)), paused=np.bool_(f.paused), mode=f.mode)
                for f in frames[::50]]
    for frame in as_numpy:  # float32 probabilities: rounded as the Python floats they convert to
        assert json.loads(frame_json(frame)) == documented(frame)


def test_every_camera_image_of_a_session_decodes_to_the_camera_s_pixels():
    _, images = a_session_s_frames_and_images()
    assert len({labels.tobytes() for labels in images}) > 20  # the view changed
    camera = LiveSession("coach", seed=5).env.camera
    for labels in images:
        url = png_data_url(camera.render(labels))
        image = Image.open(io.BytesIO(base64.b64decode(url.removeprefix("data:image/png;base64,"))))
        assert (image.size, image.mode) == ((80, 60), "RGB")
        assert image.tobytes() == PALETTE[labels].tobytes()  # decoded by Pillow, pixel for pixel
