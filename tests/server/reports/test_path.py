"""The path of a report from the command to the written files passes each file once.

A profiler hook follows `coachlab report live` through the code of ours it runs: the command's
module hands the request to the report's pipeline module and is not called back; no file of the
report path (the command, the pipelines, the renderers) is entered again while a call it made is
still running; and the live report never passes through another study's code."""

from __future__ import annotations

import inspect
import sys
from pathlib import Path

import pytest

from server.cli import main
from study.robot.press_judging import ModelTrainerConfig
from tests.factories import synthetic_robot_export

ROOT = Path(__file__).resolve().parents[3]
REPORT_PATH = ("server/cli/report.py", "server/reports/", "analysis/render.py", "analysis/plots.py",
               "analysis/live/press_models_report.py")
"""The command, the pipelines and the renderers: the files a reader follows from the command to the files."""


def trace(run, *, root: Path = ROOT, report_path: tuple[str, ...] = REPORT_PATH):
    """Call run() under a profiler hook: its result, the files under `root` (tests left out) in the order
    they are first entered by a call, and every re-entry of a `report_path` file while a call it made is
    still on the stack (a call back into a file the path had gone on from)."""
    stack: list[str] = []
    order: list[str] = []
    reentries: list[list[str]] = []

    def hook(frame, event, arg):
        if event not in ("call", "return"):
            return
        code = frame.f_code
        path = Path(code.co_filename)
        if not path.is_relative_to(root) or path.is_relative_to(root / "tests") or ".venv" in path.parts:
            return
        name = str(path.relative_to(root))
        if event == "return":
            if stack and stack[-1] == name:
                stack.pop()
            return
        if not code.co_flags & inspect.CO_OPTIMIZED:  # a module's or class's body, run by an import: no step
            return
        if name.startswith(report_path) and stack and stack[-1] != name and name in stack:
            reentries.append(stack[stack.index(name):] + [name])
        if name not in order:
            order.append(name)
        stack.append(name)

    sys.setprofile(hook)
    try:
        result = run()
    finally:
        sys.setprofile(None)
    return result, order, reentries


@pytest.mark.slow
def test_the_live_report_goes_from_the_command_to_the_files_without_going_back(tmp_path, capsys):
    export = synthetic_robot_export(tmp_path / "export", [("adv", "coach", 1, ModelTrainerConfig("advantage"))],
                                    seconds=3.0, test_episodes=1)
    out = tmp_path / "report"
    code, order, reentries = trace(lambda: main(["report", "live", "--csv", str(export / "live_sessions.csv"),
                                                 "--behavior", "follow", "--out", str(out)]))
    assert code == 0 and (out / "report.html").exists() and (out / "press_models.png").exists()
    pipeline = [name for name in order if name.startswith(("server/cli/report.py", "server/reports/"))]
    assert pipeline[:2] == ["server/cli/report.py", "server/reports/live.py"]
    assert reentries == []
    assert [name for name in order if name.startswith(("server/dog/", "analysis/dog/", "study/dog/",
                                                       "server/robot_study/", "analysis/robot_study/"))] == []
    capsys.readouterr()


def test_the_tracer_sees_a_call_back_into_a_file_on_the_stack(tmp_path, monkeypatch):
    (tmp_path / "top.py").write_text("import low\n\ndef run():\n    return low.work(helper)\n\n"
                                     "def helper():\n    return 1\n")
    (tmp_path / "low.py").write_text("def work(callback):\n    return callback() + 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    import top

    result, order, reentries = trace(top.run, root=tmp_path, report_path=("top.py", "low.py"))
    assert result == 2 and order == ["top.py", "low.py"]
    assert reentries == [["top.py", "low.py", "top.py"]]
