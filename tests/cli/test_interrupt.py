"""Ctrl-C at a terminal sends SIGINT to the whole process group (masweep, its dask workers):
at any moment it is one line on stderr and exit status 130, no traceback, and every scene
finished before it is kept, whole.  Under the threads scheduler the scenes still running are
abandoned, leaving nothing on disk, so the count the line gives stays true after the exit."""

import os
import signal
import subprocess
import time

import pytest
import xarray as xr
from support.campaigns import BASE, make_campaign
from support.command import masweep

from sweep import execute
from sweep.combine import open_campaign
from sweep.index import read_index
from sweep.store import Store

#: 24 scenes of about a third of a second each: a run still going when the first is done.
SLOW = dict(BASE, milling_time="5 h", numerics={"particles": 512})
VELOCITIES = [f"{2 + 0.125 * i:g} m/s" for i in range(24)]


def start(*args) -> subprocess.Popen:
    """masweep in a process group of its own, as a terminal starts a command."""
    return subprocess.Popen(
        [*masweep(), *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )


def ctrl_c(process: subprocess.Popen) -> tuple[str, str]:
    os.killpg(process.pid, signal.SIGINT)
    return process.communicate(timeout=60)


def messages(stderr: str) -> list[str]:
    """The lines of stderr other than the progress bar's last frame."""
    return [line for line in stderr.splitlines() if line and not line.startswith("scenes ")]


def test_ctrl_c_during_a_run_is_one_line_and_keeps_the_finished_scenes(tmp_path):
    campaign = make_campaign(tmp_path, {"mill.impact_velocity": VELOCITIES}, base=SLOW)
    process = start("run", campaign.path, "--out", tmp_path / "out", "--workers", "2")
    scenes = tmp_path / "out" / campaign.name / "scenes"
    deadline = time.monotonic() + 60
    while not list(scenes.glob("*.nc.json")) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert process.poll() is None, "the run ended before it could be interrupted"
    stdout, stderr = ctrl_c(process)
    assert process.returncode == 130
    assert "Traceback" not in stderr and "Error" not in stderr
    finished = [path.name.removesuffix(".nc") for path in scenes.glob("*.nc")]
    assert 1 <= len(finished) < len(VELOCITIES)
    # the count it gives is what is on disk
    assert messages(stderr) == [
        f"interrupted: {len(finished)} of {len(VELOCITIES)} scenes done and kept; run the same "
        "command again to resume"
    ]
    target = Store(tmp_path / "out" / campaign.name)
    for scene_id in finished:
        summary, problem = target.check_scene(scene_id, checksum=True)
        assert summary is not None and problem is None, (scene_id, problem)


@pytest.mark.parametrize("delay", [0.3, 1.5])
def test_ctrl_c_while_the_command_starts_is_one_line(tmp_path, delay):
    # 0.3 s: typer parsing, or the modules' imports; 1.5 s: the imports or the cluster's start
    campaign = make_campaign(tmp_path, {"mill.impact_velocity": VELOCITIES}, base=SLOW)
    process = start("run", campaign.path, "--out", tmp_path / "out", "--workers", "2")
    time.sleep(delay)
    _, stderr = ctrl_c(process)
    assert process.returncode == 130
    assert "Traceback" not in stderr
    assert len(messages(stderr)) == 1 and "interrupted" in stderr


def test_ctrl_c_under_threads_abandons_the_running_scenes_and_the_rerun_completes_them(tmp_path):
    """Threads cannot be killed: the scenes running at Ctrl-C used to run on, and store their
    files after the line that counted the scenes kept."""
    velocities = VELOCITIES[:8]
    campaign = make_campaign(tmp_path, {"mill.impact_velocity": velocities}, base=SLOW)
    out = tmp_path / "out"
    process = start("run", campaign.path, "--out", out, "--scheduler", "threads", "--workers", "2")
    scenes = out / campaign.name / "scenes"
    deadline = time.monotonic() + 60
    while not list(scenes.glob("*.nc.json")) and time.monotonic() < deadline:
        time.sleep(0.02)
    assert process.poll() is None, "the run ended before it could be interrupted"
    _, stderr = ctrl_c(process)
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr
    # the process has ended: every thread with it, so what is on disk now is final
    finished = {path.name.removesuffix(".nc") for path in scenes.glob("*.nc")}
    assert 1 <= len(finished) < len(velocities)
    assert messages(stderr) == [
        f"interrupted: {len(finished)} of {len(velocities)} scenes done and kept; run the same "
        "command again to resume"
    ]
    assert not list(scenes.glob(".*")), "a scene left a temporary file"
    assert {p.name.removesuffix(".nc.json") for p in scenes.glob("*.nc.json")} == finished
    target = Store(out / campaign.name)
    for scene_id in finished:
        summary, problem = target.check_scene(scene_id, checksum=True)
        assert summary is not None and problem is None, (scene_id, problem)
    rows = read_index(target.root)
    assert {row["id"] for row in rows if row["status"] == "done"} == finished
    assert {row["status"] for row in rows} <= {"done", "pending"}  # none failed

    again = start("run", campaign.path, "--out", out, "--scheduler", "threads", "--workers", "2")
    stdout, stderr = again.communicate(timeout=120)
    assert again.returncode == 0, stderr
    computed = len(velocities) - len(finished)
    assert f"({computed} computed, {len(finished)} reused)" in stdout
    reference = execute.run_campaign(campaign, tmp_path / "reference", scheduler="synchronous")
    xr.testing.assert_identical(open_campaign(target.root), open_campaign(reference.store.root))
