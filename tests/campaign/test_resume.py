"""Resuming: a killed run loses no finished scene; re-runs reuse what is there; --fresh redoes."""

import contextlib
import shutil
import signal
import subprocess
import sys
import time
import warnings

import pytest
import xarray as xr
from support.campaigns import VELOCITY_BY_RADIUS, make_campaign
from typer.testing import CliRunner

from sweep import execute
from sweep.cli import app
from sweep.combine import OutdatedCampaign, open_campaign
from sweep.index import read_index

#: `masweep` in a child process with every scene slowed down, so that the child can be
#: killed part-way through whatever the engine's speed.
DRIVER = """
import functools, sys, time
from model.engine import run_scene
from sweep import execute
from sweep.cli import app

def slow_run_scene(scene, stop=None):
    time.sleep(0.25)
    return run_scene(scene, stop)

if __name__ == "__main__":  # worker processes are spawned: they import this file
    execute.run_campaign = functools.partial(execute.run_campaign, runner=slow_run_scene)
    app(sys.argv[1:], prog_name="masweep")
"""

SCENES = 8


@pytest.fixture
def campaign(tmp_path):
    velocities = ["2 m/s", "3 m/s", "4 m/s", "5 m/s"]
    return make_campaign(tmp_path, {**VELOCITY_BY_RADIUS, "mill.impact_velocity": velocities})


def start_masweep(tmp_path, campaign, *options) -> subprocess.Popen:
    driver = tmp_path / "driver.py"
    driver.write_text(DRIVER)
    command = [
        sys.executable,
        str(driver),
        "run",
        str(campaign.path),
        "--out",
        str(tmp_path / "out"),
        *options,
    ]
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for_scenes(child: subprocess.Popen, scenes_dir, count: int, timeout: float = 60.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        finished = sorted(scenes_dir.glob("*.nc")) if scenes_dir.exists() else []
        if len(finished) >= count:
            return finished
        if child.poll() is not None:
            raise AssertionError(f"masweep ended early: {child.communicate()}")
        time.sleep(0.01)
    raise AssertionError(f"fewer than {count} scenes finished within {timeout} s")


def identity(path) -> tuple[int, int]:
    """What changes when a file is written anew (an atomic replace makes a new inode)."""
    status = path.stat()
    return status.st_ino, status.st_mtime_ns


@pytest.mark.parametrize("stop", [signal.SIGKILL, signal.SIGINT], ids=["kill-9", "ctrl-c"])
def test_an_interrupted_run_resumes_without_recomputing_finished_scenes(tmp_path, campaign, stop):
    child = start_masweep(tmp_path, campaign, "--scheduler", "synchronous")
    scenes_dir = tmp_path / "out" / campaign.name / "scenes"
    wait_for_scenes(child, scenes_dir, 3)
    child.send_signal(stop)
    _, stderr = child.communicate(timeout=60)
    assert child.returncode == (-signal.SIGKILL if stop == signal.SIGKILL else 130), stderr
    assert "Traceback" not in stderr
    finished = {path.stem: identity(path) for path in scenes_dir.glob("*.nc")}
    assert 3 <= len(finished) < SCENES
    (scenes_dir / f".{next(iter(finished))}.nc.1-0000.tmp").write_text("half")  # as if cut off

    again = start_masweep(tmp_path, campaign, "--scheduler", "synchronous")
    stdout, stderr = again.communicate(timeout=120)
    assert again.returncode == 0, stderr
    assert f"{SCENES - len(finished)} computed, {len(finished)} reused" in stdout
    assert {p.stem: identity(p) for p in scenes_dir.glob("*.nc") if p.stem in finished} == finished
    assert not list(scenes_dir.glob(".*"))  # the stale temporary file is gone

    reference = execute.run_campaign(campaign, tmp_path / "reference", scheduler="synchronous")
    xr.testing.assert_identical(
        open_campaign(tmp_path / "out" / campaign.name),
        open_campaign(reference.store.root),
    )
    assert {row["status"] for row in read_index(tmp_path / "out" / campaign.name)} == {"done"}


def test_a_rerun_reuses_every_scene_and_fresh_recomputes_them(tmp_path, campaign):
    first = execute.run_campaign(campaign, tmp_path, scheduler="synchronous")
    files = {i: identity(first.store.scene_path(i)) for i in first.computed}
    combined = open_campaign(first.store.root)

    again = execute.run_campaign(campaign, tmp_path, scheduler="synchronous")
    assert set(again.reused) == set(files) and again.computed == ()
    assert {i: identity(again.store.scene_path(i)) for i in files} == files
    xr.testing.assert_identical(open_campaign(again.store.root), combined)

    fresh = execute.run_campaign(campaign, tmp_path, scheduler="synchronous", fresh=True)
    assert fresh.reused == () and set(fresh.computed) == set(files)
    for scene_id, before in files.items():
        assert identity(fresh.store.scene_path(scene_id)) != before
    xr.testing.assert_identical(open_campaign(fresh.store.root), combined)


def test_an_edited_campaign_reuses_unchanged_scenes_and_ignores_others(tmp_path):
    old = make_campaign(tmp_path, {"mill.impact_velocity": ["2 m/s", "4 m/s"]})
    new = make_campaign(tmp_path, {"mill.impact_velocity": ["4 m/s", "6 m/s"]})
    first = execute.run_campaign(old, tmp_path, scheduler="synchronous")
    dropped, kept = (entry.id for entry in old.scenes)
    before = identity(first.store.scene_path(dropped))

    edited = execute.run_campaign(new, tmp_path, scheduler="synchronous")
    assert edited.reused == (kept,) and edited.computed == (new.scenes[1].id,)
    assert identity(edited.store.scene_path(dropped)) == before  # left alone
    combined = open_campaign(edited.store.root)
    assert combined["impact_velocity"].values.tolist() == [4.0, 6.0]
    assert [row["id"] for row in read_index(edited.store.root)] == [e.id for e in new.scenes]


def test_a_corrupt_scene_file_is_recomputed(tmp_path, campaign):
    first = execute.run_campaign(campaign, tmp_path, scheduler="synchronous")
    broken = first.store.scene_path(campaign.scenes[0].id)
    broken.write_bytes(b"not netCDF")
    again = execute.run_campaign(campaign, tmp_path, scheduler="synchronous")
    assert again.computed == (campaign.scenes[0].id,)
    assert again.store.read_summary(campaign.scenes[0].id) is not None


def test_a_killed_process_pool_run_keeps_its_finished_scenes(tmp_path, campaign):
    child = start_masweep(tmp_path, campaign, "--scheduler", "processes", "--workers", "2")
    scenes_dir = tmp_path / "out" / campaign.name / "scenes"
    wait_for_scenes(child, scenes_dir, 2)
    child.send_signal(signal.SIGKILL)
    child.communicate(timeout=60)
    finished = {path.stem: identity(path) for path in scenes_dir.glob("*.nc")}
    again = execute.run_campaign(campaign, tmp_path / "out", scheduler="synchronous")
    assert set(again.reused) >= set(finished) - set(again.computed)
    assert not again.failed and len(again.done) == SCENES
    assert all(again.store.read_summary(i) is not None for i in finished)


class StoresThenStops:
    """An executor stopped by Ctrl-C while results are on their way: it runs and stores the
    first `stored` scenes but hands only `handed` of their results over, as a pool's workers
    go on storing scenes while the run shuts down."""

    def __init__(self, stored: int, handed: int):
        self.stored, self.handed = stored, handed

    def run(self, tasks, on_result):
        results = [task() for task in list(tasks.values())[: self.stored]]
        for summary in results[: self.handed]:
            on_result(summary)
        raise KeyboardInterrupt


def stop_while_storing(monkeypatch, stored: int, handed: int) -> None:
    executor = StoresThenStops(stored, handed)
    monkeypatch.setattr(execute, "open_executor", lambda *_: contextlib.nullcontext(executor))


def test_scenes_stored_while_a_run_stops_are_counted_and_indexed(tmp_path, campaign, monkeypatch):
    stop_while_storing(monkeypatch, stored=5, handed=2)
    result = CliRunner().invoke(
        app, ["run", str(campaign.path), "--out", str(tmp_path / "out"), "--scheduler", "threads"]
    )
    assert result.exit_code == 130, result.output
    assert f"interrupted: 5 of {SCENES} scenes done and kept" in result.output
    root = tmp_path / "out" / campaign.name
    on_disk = {path.stem for path in (root / "scenes").glob("*.nc")}
    assert len(on_disk) == 5
    rows = read_index(root)
    assert {row["id"] for row in rows if row["status"] == "done"} == on_disk
    assert (
        "run stopped (KeyboardInterrupt): 5 of 8 scenes done and kept"
        in (root / "run.log").read_text()
    )
    status = CliRunner().invoke(app, ["status", str(root)])
    assert f"{SCENES} scenes: 5 done, 0 failed, 3 pending" in status.output


def test_an_interrupted_edited_campaign_leaves_no_campaign_file_of_the_old_one(
    tmp_path, campaign, monkeypatch
):
    """An axis value added and the run stopped: the old campaign.nc would disagree with the
    index (8 scenes against 10), so the run removes it before it computes anything."""
    first = execute.run_campaign(campaign, tmp_path, scheduler="synchronous")
    assert first.campaign_file.exists()
    velocities = ["2 m/s", "3 m/s", "4 m/s", "4.5 m/s", "5 m/s"]
    edited = make_campaign(tmp_path, {**VELOCITY_BY_RADIUS, "mill.impact_velocity": velocities})
    stop_while_storing(monkeypatch, stored=1, handed=1)
    with pytest.raises(execute.Interrupted, match=f"{SCENES + 1} of 10 scenes done"):
        execute.run_campaign(edited, tmp_path, scheduler="synchronous")
    assert not first.campaign_file.exists()
    assert not first.campaign_file.with_name("campaign.nc.json").exists()
    assert len(read_index(first.store.root)) == 10
    monkeypatch.undo()
    resumed = execute.run_campaign(edited, tmp_path, scheduler="synchronous")
    assert len(resumed.computed) == 1 and len(resumed.reused) == SCENES + 1
    velocities = open_campaign(resumed.store.root)["impact_velocity"].values.tolist()
    assert velocities == [2.0, 3.0, 4.0, 4.5, 5.0]


def test_a_rerun_of_the_same_campaign_keeps_its_campaign_file(tmp_path, campaign):
    first = execute.run_campaign(campaign, tmp_path, scheduler="synchronous")
    before = identity(first.campaign_file)
    again = execute.run_campaign(campaign, tmp_path, scheduler="synchronous")
    assert identity(again.campaign_file) == before


def test_status_and_open_campaign_report_a_campaign_file_that_disagrees_with_the_index(
    tmp_path, campaign
):
    old = execute.run_campaign(campaign, tmp_path, scheduler="synchronous").campaign_file
    kept = tmp_path / "old-campaign.nc"
    shutil.copy(old, kept)
    velocities = ["2 m/s", "3 m/s", "4 m/s", "4.5 m/s", "5 m/s"]
    edited = make_campaign(tmp_path, {**VELOCITY_BY_RADIUS, "mill.impact_velocity": velocities})
    root = execute.run_campaign(edited, tmp_path, scheduler="synchronous").store.root
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the campaign.nc of this index: no warning
        open_campaign(root)
    assert "campaign.nc" not in CliRunner().invoke(app, ["status", str(root)]).output

    shutil.copy(kept, root / "campaign.nc")  # as a masweep before this check left it
    status = CliRunner().invoke(app, ["status", str(root)])
    assert status.exit_code == 0, status.output
    assert (
        "campaign.nc: out of date: it combines 8 finished of 8 scenes where index.csv lists 10 "
        "finished of 10; run the campaign again to rebuild it"
    ) in status.output
    with pytest.warns(OutdatedCampaign, match="8 finished of 8 scenes .* 10 finished of 10"):
        open_campaign(root)


@pytest.mark.slow  # a local cluster's start and stop (10-20 s); the default run has the
# deterministic test above, an executor stopped while it stores
def test_ctrl_c_of_a_process_pool_run_counts_what_is_on_disk(tmp_path, campaign):
    """Scenes that the workers store while the run shuts down are counted and indexed: the
    message, index.csv and the scene files agree."""
    child = start_masweep(tmp_path, campaign, "--scheduler", "processes", "--workers", "2")
    root = tmp_path / "out" / campaign.name
    wait_for_scenes(child, root / "scenes", 2)
    child.send_signal(signal.SIGINT)
    _, stderr = child.communicate(timeout=60)
    assert child.returncode == 130, stderr
    on_disk = {path.stem for path in (root / "scenes").glob("*.nc")}
    assert f"interrupted: {len(on_disk)} of {SCENES} scenes done and kept" in stderr
    assert {row["id"] for row in read_index(root) if row["status"] == "done"} == on_disk
