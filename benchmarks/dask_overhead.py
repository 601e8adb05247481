"""What the local process pool of `masweep run` costs: per-scene overhead and parallel efficiency.

Two measurements, side by side in one run (`run()`; `python benchmarks/dask_overhead.py`):

overhead     a campaign of 200 tiny scenes (32 particles, 2 minutes of milling) on the
             pool of every core.  Per-scene overhead = (execution wall time x workers -
             the engines' own time) / scenes: all that a scene costs beyond the engine
             (dispatch, transfer, writing its netCDF file, index updates).  Target < 20 ms.
             The same campaign run synchronously (no pool) splits it into what storing a
             scene costs anyway and what the pool adds.
efficiency   the default campaign (campaigns/cu-spex.toml, what `make campaign` runs) on 1
             worker, then on 2: T1 / (2 T2), with T the execution wall time.
             Target >= 85 %.  (About four minutes.)

The pool's start-up and the final combination into campaign.nc happen once per campaign;
they are reported separately and not charged to the scenes.
"""

import json
import os
import tempfile
from pathlib import Path

from sweep.campaign import load_campaign
from sweep.execute import default_workers, run_campaign

DEFAULT_CAMPAIGN = Path(__file__).resolve().parent.parent / "campaigns" / "cu-spex.toml"
OVERHEAD_TARGET_MS = 20.0
EFFICIENCY_TARGET = 0.85

CAMPAIGN = """
[campaign]
name = {name}

[scene]
milling_time = {milling_time}
output_interval = {output_interval}

[scene.numerics]
particles = {particles}

[[scene.powder]]
material = "Cu"
particle_radius = "25 um"

[sweep]
"mill.impact_velocity" = {velocities}
"powder.Cu.particle_radius" = {radii}
"""


def write_campaign(
    folder: Path,
    name: str,
    velocities: int,
    radii: int,
    milling_time: str,
    output_interval: str,
    particles: int,
):
    text = CAMPAIGN.format(
        name=json.dumps(name),
        milling_time=json.dumps(milling_time),
        output_interval=json.dumps(output_interval),
        particles=particles,
        velocities=json.dumps([f"{2 + 0.1 * i:.1f} m/s" for i in range(velocities)]),
        radii=json.dumps([f"{20 + 5 * i} um" for i in range(radii)]),
    )
    path = folder / f"{name}.toml"
    path.write_text(text)
    return load_campaign(path)


def measure(campaign, out: Path, workers: int, scheduler: str = "processes") -> dict:
    report = run_campaign(campaign, out, scheduler=scheduler, workers=workers, fresh=True)
    assert not report.failed, [s.error for s in report.failed]
    engine = sum(s.wall_time_s for s in report.summaries.values())
    return {
        "scenes": len(report.summaries),
        "workers": workers,
        "engine_s": engine,
        **{f"{phase}_s": seconds for phase, seconds in report.timings.items()},
    }


def beyond_engine(run: dict) -> float:
    """Seconds per scene of worker time not spent in the engine."""
    return (run["execute_s"] * run["workers"] - run["engine_s"]) / run["scenes"]


def machine_load() -> float:
    """Runnable processes per core over the last minute (os.getloadavg)."""
    return os.getloadavg()[0] / default_workers()


def run() -> dict:
    load_before = machine_load()
    with tempfile.TemporaryDirectory(prefix="masweep-bench-") as folder:
        folder = Path(folder)
        tiny = write_campaign(folder, "tiny", 20, 10, "2 min", "1 min", 32)
        default = load_campaign(DEFAULT_CAMPAIGN)
        workers = default_workers()
        alone = measure(tiny, folder / "out", 1, scheduler="synchronous")
        pool = measure(tiny, folder / "out", workers)
        one = measure(default, folder / "one", 1)
        two = measure(default, folder / "two", 2)
    overhead = beyond_engine(pool)
    efficiency = one["execute_s"] / (2 * two["execute_s"])
    result = {
        "overhead_ms_per_scene": 1e3 * overhead,
        "overhead_target_ms": OVERHEAD_TARGET_MS,
        "overhead_ok": 1e3 * overhead < OVERHEAD_TARGET_MS,
        "storing_ms_per_scene": 1e3 * beyond_engine(alone),  # without any pool
        "pool_adds_ms_per_scene": 1e3 * (overhead - beyond_engine(alone)),
        "engine_ms_per_tiny_scene": 1e3 * pool["engine_s"] / pool["scenes"],
        "efficiency_2_workers": efficiency,
        "efficiency_target": EFFICIENCY_TARGET,
        "efficiency_ok": efficiency >= EFFICIENCY_TARGET,
        "engine_s_per_default_scene": one["engine_s"] / one["scenes"],
        "load_per_core": load_before,  # others' processes: the benchmark's own come later
        "runs": {
            "overhead": pool,
            "synchronous": alone,
            "efficiency_1_worker": one,
            "efficiency_2_workers": two,
        },
    }
    print_report(result)
    return result


#: Above this load per core (others' processes) the timings say more about them than the pool.
BUSY_LOAD = 0.5


def print_report(result: dict) -> None:
    pool = result["runs"]["overhead"]
    one, two = result["runs"]["efficiency_1_worker"], result["runs"]["efficiency_2_workers"]
    print(f"dask process pool, {pool['workers']} workers:")
    print(
        f"  overhead   {result['overhead_ms_per_scene']:6.1f} ms per scene beyond the engine "
        f"({result['engine_ms_per_tiny_scene']:.1f} ms) over {pool['scenes']} tiny scenes; "
        f"target < {OVERHEAD_TARGET_MS:g} ms: {'ok' if result['overhead_ok'] else 'MISSED'}"
    )
    print(
        f"             of which storing the scene (as when run synchronously) "
        f"{result['storing_ms_per_scene']:.1f} ms, "
        f"the pool {result['pool_adds_ms_per_scene']:.1f} ms"
    )
    print(
        f"  efficiency {100 * result['efficiency_2_workers']:6.1f} % on 2 workers against 1 "
        f"on the default campaign ({one['execute_s']:.1f} s vs {two['execute_s']:.1f} s, "
        f"{two['scenes']} scenes of {result['engine_s_per_default_scene']:.2f} s on average); "
        f"target >= {100 * EFFICIENCY_TARGET:g} %: "
        f"{'ok' if result['efficiency_ok'] else 'MISSED'}"
    )
    print(
        f"  once per campaign: pool start-up {pool['startup_s']:.1f} s, "
        f"combining {pool['scenes']} scenes into campaign.nc {pool['combine_s']:.1f} s"
    )
    if result["load_per_core"] > BUSY_LOAD:
        print(
            f"  warning: the machine was busy when this began (load {result['load_per_core']:.1f} "
            "per core): rerun on a quiet machine before trusting these numbers"
        )


if __name__ == "__main__":  # the pool's workers are spawned: they import this file
    run()
