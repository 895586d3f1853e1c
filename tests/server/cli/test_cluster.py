"""`--cluster ADDRESS`: robot table, cliff and power on a Dask cluster of separate worker processes, started here,
give the local process pool's results bit for bit (wall-clock figures aside)."""

from __future__ import annotations

import json

import pytest

from server.cli import main

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def cluster():
    """A scheduler and two worker processes (one thread each) on this machine."""
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=40) as c:
        yield c.scheduler_address


def _out(capsys, argv) -> dict:
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def _without_wall(r: dict) -> dict:
    r = {k: v for k, v in r.items() if k != "wall_seconds"}
    r["runs"] = [{k: v for k, v in run.items() if k != "wall_seconds"} for run in r["runs"]]
    return r


@pytest.mark.slow
def test_robot_table_on_a_cluster_equals_the_local_pool(cluster, capsys):
    argv = ["robot", "table", "--seeds", "1", "--seconds", "6", "--behavior", "follow", "--trainer", "rewarder",
            "--reading", "live", "--format", "json"]
    local = _out(capsys, [*argv, "--workers", "2"])
    remote = _out(capsys, [*argv, "--cluster", cluster])
    assert len(remote["runs"]) == 2 and remote["unlearning"]
    assert _without_wall(remote) == _without_wall(local)


@pytest.mark.slow
def test_cliff_and_power_on_a_cluster_equal_the_local_runs(cluster, capsys, tmp_path):
    argv = ["cliff", "--runs", "3", "--episodes", "4", "--agents", "q,coach", "--strategies", "task,action",
            "--format", "json", "--no-progress"]
    local = _out(capsys, [*argv, "--out", str(tmp_path / "local")])
    remote = _out(capsys, [*argv, "--out", str(tmp_path / "remote"), "--cluster", cluster])
    local.pop("elapsed_s"), remote.pop("elapsed_s")
    assert remote == local
    for name in ("steps.csv",):
        assert (tmp_path / "remote" / name).read_bytes() == (tmp_path / "local" / name).read_bytes()
    argv = ["power", "--participants", "30,60", "--reps", "40", "--format", "json", "--no-progress"]
    assert _out(capsys, [*argv, "--cluster", cluster]) == _out(capsys, argv)


def test_an_unreachable_cluster_is_one_line_and_exit_2(capsys):
    assert main(["robot", "table", "--seeds", "1", "--seconds", "1", "--behavior", "follow", "--algorithm", "coach",
                 "--no-unlearning", "--cluster", "tcp://127.0.0.1:9"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--cluster" in err and "127.0.0.1:9" in err
