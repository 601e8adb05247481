"""`masweep run`, `status`, `show` and `plot` through the CLI."""

import functools
from pathlib import Path

import pytest
from support.campaigns import BASE, VELOCITY_BY_RADIUS, fail_on_large_particles, make_campaign
from typer.testing import CliRunner

import sweep.cli.run as command
from sweep import execute, store
from sweep.cli import app

REPO = Path(__file__).resolve().parents[2]


def invoke(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def campaign_file(folder, sweep=VELOCITY_BY_RADIUS, **options) -> Path:
    return make_campaign(folder, sweep, **options).path


def test_run_prints_a_summary_and_exits_0(tmp_path):
    path = campaign_file(tmp_path)
    result = invoke("run", path, "--out", tmp_path / "out", "--scheduler", "synchronous")
    assert result.exit_code == 0, result.output
    assert "tiny: 4 scenes, 4 done (4 computed, 0 reused), 0 failed" in result.stdout
    assert (tmp_path / "out" / "tiny" / "campaign.nc").exists()
    again = invoke("run", path, "--out", tmp_path / "out", "--scheduler", "synchronous")
    assert "4 done (0 computed, 4 reused)" in again.stdout


def test_run_lists_the_scenes_that_left_the_domain(tmp_path):
    base = {**BASE, "mill": {"coating_thickness": "10 um"}}
    campaign = make_campaign(tmp_path, {"mill.impact_velocity": ["2 m/s", "30 m/s"]}, base=base)
    result = invoke("run", campaign.path, "--out", tmp_path, "--scheduler", "synchronous")
    assert result.exit_code == 0, result.output
    listing = result.stdout.split("Scenes that left the model's domain:")[1]
    fast = campaign.scenes[1]
    assert f"{fast.id} (impact_velocity=30 m/s)" in listing
    assert "validity_approach_reaches_coating = " in listing
    assert "reached 95 % of the coating thickness" in listing  # the counter's long_name


def test_run_exits_1_when_a_scene_fails_and_says_which(tmp_path, monkeypatch):
    path = campaign_file(tmp_path)
    monkeypatch.setattr(
        command.execute,
        "run_campaign",
        functools.partial(execute.run_campaign, runner=fail_on_large_particles),
    )
    result = invoke("run", path, "--out", tmp_path, "--scheduler", "threads")
    assert result.exit_code == 1, result.output
    assert "2 done (2 computed, 0 reused), 2 failed" in result.stdout
    assert result.stdout.count("RuntimeError: injected failure") == 2
    assert "run.log" in result.stdout

    status = invoke("status", tmp_path / "tiny")
    assert status.exit_code == 0, status.output
    assert "4 scenes: 2 done, 2 failed, 0 pending" in status.stdout
    assert "particle_radius=50 um" in status.stdout and "injected failure" in status.stdout


@pytest.mark.parametrize(
    "options",
    [
        ["--scheduler", "bogus"],
        ["--scheduler", "tcp://127.0.0.1:9"],
        ["--workers", "0"],
        ["--workers", "many"],
    ],
    ids=["unknown-scheduler", "unreachable-scheduler", "no-workers", "workers-not-a-number"],
)
def test_bad_options_exit_2_and_create_nothing(tmp_path, monkeypatch, options):
    monkeypatch.setattr(execute, "CONNECT_TIMEOUT", "1s")
    path = campaign_file(tmp_path)
    result = invoke("run", path, "--out", tmp_path / "out", *options)
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    assert not (tmp_path / "out").exists()


def test_an_out_that_is_a_file_exits_2(tmp_path):
    (tmp_path / "out").write_text("")
    result = invoke("run", campaign_file(tmp_path), "--out", tmp_path / "out")
    assert result.exit_code == 2 and "is not a folder" in result.stderr


def test_a_second_run_on_a_busy_campaign_folder_exits_2(tmp_path):
    path = campaign_file(tmp_path)
    with store.Store(tmp_path / "out" / "tiny").prepare(recompute=[]):
        result = invoke("run", path, "--out", tmp_path / "out", "--scheduler", "synchronous")
    assert result.exit_code == 2 and "another masweep run is using" in result.stderr


def test_a_bad_campaign_is_one_line_exit_2_and_creates_nothing(tmp_path):
    """(The corpus in tests/campaign/malformed/ holds `run` to this too: tests/campaign/test_malformed.py.)"""
    path = tmp_path / "bad.toml"
    path.write_text('[campaign]\nname = "bad"\n[scene]\nmilling_time = "5 parsecs"\n')
    result = invoke("run", path, "--out", tmp_path / "out")
    assert result.exit_code == 2
    assert result.stderr.startswith(f"{path}: scene.milling_time: ")
    assert result.stderr.count("\n") == 1 and result.stdout == ""
    assert not (tmp_path / "out").exists()


def test_the_smoke_campaign_runs(tmp_path):
    result = invoke(
        "run", REPO / "campaigns" / "smoke.toml", "--out", tmp_path, "--scheduler", "synchronous"
    )
    assert result.exit_code == 0, result.output
    assert "smoke: 4 scenes, 4 done" in result.stdout


# --- status, show, plot ------------------------------------------------------------------


@pytest.fixture
def finished_run(tmp_path):
    path = campaign_file(tmp_path)
    assert invoke("run", path, "--out", tmp_path, "--scheduler", "synchronous").exit_code == 0
    return tmp_path / "tiny"


def test_status_counts_the_scenes(finished_run):
    result = invoke("status", finished_run)
    assert result.exit_code == 0
    assert "tiny: 4 scenes: 4 done, 0 failed, 0 pending" in result.stdout


def test_status_of_a_folder_without_a_run_exits_2(tmp_path):
    result = invoke("status", tmp_path)
    assert result.exit_code == 2 and "index.csv" in result.stderr


@pytest.mark.parametrize("which", ["campaign", "scene"])
def test_show_summarises_a_file(finished_run, which):
    path = (
        finished_run / "campaign.nc"
        if which == "campaign"
        else next((finished_run / "scenes").glob("*.nc"))
    )
    result = invoke("show", path)
    assert result.exit_code == 0, result.output
    for text in (
        "time=6, species=1",
        "Coordinates:",
        "  time (time) [s]: milling time",
        "Variables:",
        "[m]: volume-weighted median diameter of the volume-equivalent sphere (2 R_p)",
        "Final values:",
        "d50 = ",
        " m, hardness_mean = ",
        " Pa, shape_factor_mean = ",
        "Validity:",
        "validity_approach_reaches_coating [domain]: final ",
        "[information]",
    ):
        assert text in result.stdout, text
    if which == "campaign":
        assert "(impact_velocity, particle_radius, time) [m]" in result.stdout
        assert "per scene, the counters above zero:" in result.stdout


def test_show_rejects_a_file_that_is_not_netcdf(tmp_path):
    path = tmp_path / "x.nc"
    path.write_text("no")
    result = invoke("show", path)
    assert result.exit_code == 2 and "cannot read" in result.stderr


def test_plot_writes_figures_and_prints_their_paths(finished_run, tmp_path):
    result = invoke("plot", finished_run / "campaign.nc", "--out", tmp_path / "figures")
    assert result.exit_code == 0, result.output
    paths = [Path(line) for line in result.stdout.split()]
    assert {p.name for p in paths} == {
        "campaign_d50.png",
        "campaign_hardness_mean.png",
        "campaign_shape_factor_mean.png",
        "campaign_final_d50_map.png",
    }
    assert all(p.stat().st_size > 1000 and p.read_bytes()[:4] == b"\x89PNG" for p in paths)
    scene = next((finished_run / "scenes").glob("*.nc"))
    result = invoke("plot", scene)
    assert result.exit_code == 0 and len(result.stdout.split()) == 3
