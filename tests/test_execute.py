"""Executing campaigns: identical results on every scheduler, failures and dead workers.

`make_campaign` writes a small campaign file and loads it (the other test modules import
it); the scenes are tiny (32 particles, 5 minutes of milling) so that runs are quick.
"""

import dataclasses
import json
import os
from pathlib import Path

import pytest
import xarray as xr

from model.engine import run_scene
from sweep import execute, store
from sweep.campaign import Campaign, load_campaign

BASE = {
    "milling_time": "5 min",
    "output_interval": "1 min",
    "numerics": {"particles": 32},
    "powder": [{"material": "Cu", "particle_radius": "25 um"}],
}

VELOCITY_BY_RADIUS = {
    "mill.impact_velocity": ["2 m/s", "4 m/s"],
    "powder.Cu.particle_radius": ["25 um", "50 um"],
}


def make_campaign(
    folder: Path,
    sweep: dict[str, list],
    *,
    name="tiny",
    base=None,
    replicates=1,
    zipped=False,
    seed=1,
) -> Campaign:
    """Write folder/<name>.toml sweeping `sweep` (path -> values as written) and load it.

    Factorial, or every axis in one [[sweep.together]] table if `zipped`; an `effects`
    value is written '+'-joined ("deformation+hardening").
    """
    sweep = {
        path: [v.split("+") if path == "effects" else v for v in values]
        for path, values in sweep.items()
    }
    lines = [
        "[campaign]",
        f"name = {json.dumps(name)}",
        f"seed = {seed}",
        f"replicates = {replicates}",
        "",
        *_toml_tables("scene", base or BASE),
    ]
    if sweep:
        lines += ["[[sweep.together]]" if zipped else "[sweep]"]
        lines += [f"{json.dumps(path)} = {json.dumps(values)}" for path, values in sweep.items()]
    path = Path(folder) / f"{name}.toml"
    path.write_text("\n".join(lines) + "\n")
    return load_campaign(path)


def _toml_tables(name: str, table: dict) -> list[str]:
    """A table of scalars, sub-tables and arrays of tables (the [scene] shape) as TOML."""

    def is_table_array(value):
        return isinstance(value, list) and bool(value) and isinstance(value[0], dict)

    lines = [f"[{name}]"]
    lines += [
        f"{key} = {json.dumps(value)}"
        for key, value in table.items()
        if not isinstance(value, dict) and not is_table_array(value)
    ]
    for key, value in table.items():
        if isinstance(value, dict):
            lines += _toml_tables(f"{name}.{key}", value)
        elif is_table_array(value):
            for item in value:
                lines += [f"[[{name}.{key}]]", *(f"{k} = {json.dumps(v)}" for k, v in item.items())]
    return lines


def without_run_attrs(ds: xr.Dataset) -> xr.Dataset:
    """A scene dataset less what legitimately differs between runs (the engine's wall time)."""
    ds = ds.copy()
    ds.attrs.pop("wall_time_s", None)
    return ds


def scene_datasets(root: Path) -> dict[str, xr.Dataset]:
    return {
        p.stem: without_run_attrs(store.load_netcdf(p))
        for p in sorted((root / "scenes").glob("*.nc"))
    }


# --- identical results ------------------------------------------------------------------


@pytest.fixture(scope="module")
def tcp_cluster():
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    ) as cluster:
        yield cluster.scheduler_address


TWO_SPECIES = {
    **BASE,
    "powder": [
        {"material": "Cu", "volume_fraction": 0.7, "particle_radius": "25 um"},
        {"material": "Nb", "volume_fraction": 0.3, "particle_radius": "25 um"},
    ],
}


def test_every_scheduler_and_worker_count_gives_identical_results(tmp_path, tcp_cluster):
    # two species: the engine's mixing goes through matrix products, where a BLAS could
    # differ between a worker process and this one
    campaign = make_campaign(
        tmp_path, {"mill.impact_velocity": ["2 m/s", "4 m/s"]}, base=TWO_SPECIES, replicates=4
    )  # 8 scenes
    runs = {
        "synchronous": ("synchronous", 1),
        "threads-2": ("threads", 2),
        "processes-1": ("processes", 1),
        "processes-2": ("processes", 2),
        "tcp": (tcp_cluster, None),
    }
    results = {}
    for label, (scheduler, workers) in runs.items():
        report = execute.run_campaign(
            campaign, tmp_path / label, scheduler=scheduler, workers=workers
        )
        assert not report.failed and len(report.done) == 8
        results[label] = (store.open_campaign(report.store.root), scene_datasets(report.store.root))
    reference, reference_scenes = results.pop("synchronous")
    assert set(reference.dims) == {"impact_velocity", "replicate", "time", "species", "size_bin"}
    for combined, scenes in results.values():
        xr.testing.assert_identical(combined, reference)
        assert scenes.keys() == reference_scenes.keys()
        for scene_id, ds in scenes.items():
            xr.testing.assert_identical(ds, reference_scenes[scene_id])


def test_results_do_not_depend_on_completion_order(tmp_path):
    """Scenes finishing in reverse order give the same campaign.nc."""
    campaign = make_campaign(tmp_path, VELOCITY_BY_RADIUS)
    forward = execute.run_campaign(campaign, tmp_path / "forward", scheduler="synchronous")
    reversed_campaign = dataclasses.replace(campaign, scenes=campaign.scenes[::-1])
    backward = execute.run_campaign(
        reversed_campaign, tmp_path / "backward", scheduler="synchronous"
    )
    xr.testing.assert_identical(
        store.open_campaign(forward.store.root), store.open_campaign(backward.store.root)
    )


# --- failures ---------------------------------------------------------------------------

FAILING_RADIUS = 50e-6


def fail_on_large_particles(scene):
    """Test runner: the engine, except that scenes of 50 um particles raise."""
    if scene.powder[0].particle_radius == FAILING_RADIUS:
        raise RuntimeError("injected failure")
    return run_scene(scene)


def test_a_failing_scene_is_recorded_and_the_others_complete(tmp_path):
    campaign = make_campaign(tmp_path, VELOCITY_BY_RADIUS)
    report = execute.run_campaign(
        campaign, tmp_path, scheduler="threads", workers=2, runner=fail_on_large_particles
    )
    assert len(report.failed) == 2 and len(report.done) == 2
    rows = {row["id"]: row for row in store.read_index(report.store.root)}
    for entry in campaign.scenes:
        row = rows[entry.id]
        if entry.coords["particle_radius"] == FAILING_RADIUS:
            assert row["status"] == "failed"
            assert row["error"] == "RuntimeError: injected failure"
            assert "fail_on_large_particles" in row["traceback"]
            assert not report.store.scene_path(entry.id).exists()
        else:
            assert row["status"] == "done" and float(row["d50_final"]) > 0
    log = report.store.log_path.read_text()
    assert log.count("injected failure") >= 2 and "Traceback" in log
    combined = store.open_campaign(report.store.root)
    failed = combined["d50"].sel(particle_radius=FAILING_RADIUS)
    assert bool(failed.isnull().all())
    assert bool(combined["d50"].sel(particle_radius=25e-6).notnull().all())


def die_once(scene):
    """Test runner: the first scene to run kills its worker process (once per campaign)."""
    marker = Path(os.environ["MASWEEP_TEST_MARKER"])
    try:
        marker.touch(exist_ok=False)
    except FileExistsError:
        return run_scene(scene)
    os._exit(1)


def test_a_dead_worker_loses_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv("MASWEEP_TEST_MARKER", str(tmp_path / "died"))  # inherited by workers
    campaign = make_campaign(tmp_path, VELOCITY_BY_RADIUS)
    report = execute.run_campaign(
        campaign, tmp_path / "out", scheduler="processes", workers=2, runner=die_once
    )
    assert (tmp_path / "died").exists()
    assert not report.failed and len(report.done) == 4
    reference = execute.run_campaign(campaign, tmp_path / "reference", scheduler="synchronous")
    xr.testing.assert_identical(
        store.open_campaign(report.store.root), store.open_campaign(reference.store.root)
    )


def test_bad_scheduler_and_workers_are_rejected_before_anything_is_created(tmp_path, monkeypatch):
    monkeypatch.setattr(execute, "CONNECT_TIMEOUT", "1s")
    campaign = make_campaign(tmp_path, VELOCITY_BY_RADIUS)
    for options in ({"scheduler": "cluster"}, {"scheduler": "tcp://nohost"}, {"workers": 0}):
        with pytest.raises(execute.SchedulerError):
            execute.run_campaign(campaign, tmp_path / "out", **options)
    with pytest.raises(execute.SchedulerError, match="cannot reach"):
        execute.run_campaign(campaign, tmp_path / "out", scheduler="tcp://127.0.0.1:9")
    assert not (tmp_path / "out").exists()
