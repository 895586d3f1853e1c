"""A normal (non-editable) install serves the pages: static/ ships as package data.

`docker build` cannot run here, so this is the image's install step without Docker: the
wheel is built from the checkout, installed into a folder of its own, and a server started
from that folder (not the checkout) must serve the pages (the dog study, live training, the robot study) and the API.
"""

import os
import subprocess
import sys
import time

import httpx
import pytest

from tests.conftest import ROOT, free_port

pytestmark = pytest.mark.slow


def test_an_installed_wheel_serves_the_study_page(tmp_path):
    wheels, target = tmp_path / "wheels", tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps",
                    "-w", str(wheels), str(ROOT)], check=True, cwd=tmp_path)
    (wheel,) = wheels.glob("coachlab-*.whl")
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(target), str(wheel)],
                   check=True)
    port = free_port()
    env = {**os.environ, "PYTHONPATH": str(target), "COACHLAB_ADMIN_TOKEN": "t" * 32}
    code = ("import sys, server, uvicorn; from server.core.app import create_app; from server.core.config import Settings; "
            f"assert server.__file__.startswith({str(target)!r}), server.__file__; "
            f"uvicorn.run(create_app(Settings(database_url='sqlite:///{tmp_path}/x.db')), port={port}, log_level='warning')")
    proc = subprocess.Popen([sys.executable, "-c", code], cwd=tmp_path, env=env)
    try:
        deadline = time.monotonic() + 30
        while True:
            assert proc.poll() is None, "the installed server exited"
            try:
                page = httpx.get(f"http://127.0.0.1:{port}/study/", timeout=2)
                break
            except httpx.TransportError:
                assert time.monotonic() < deadline, "the installed server did not answer"
                time.sleep(0.2)
        assert page.status_code == 200 and "<script" in page.text
        for asset in ("dog.js", "style.css"):
            assert httpx.get(f"http://127.0.0.1:{port}/study/{asset}").status_code == 200
        for other in ("live", "robot-study"):
            assert "<script" in httpx.get(f"http://127.0.0.1:{port}/{other}/").text, other
        assert httpx.get(f"http://127.0.0.1:{port}/api/study").status_code == 200
    finally:
        proc.terminate()
        proc.wait(timeout=10)
