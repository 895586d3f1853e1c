"""The socket's frame text, written out by hand (server.live.messages.frame_json): valid JSON, the documented fields."""

from __future__ import annotations

import base64
import io
import json

import numpy as np
from PIL import Image

from server.live.messages import frame_json, png_data_url
from study.live import Frame, LiveSession
from study.robot.camera import PALETTE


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
