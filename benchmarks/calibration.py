"""What `masweep calibrate` costs: evaluations per second on the default scene.

Two constants (powder.Cu.fracture_strain, powder.Cu.cold_work_strain) of the default campaign's
scene (campaigns/cu-spex.toml, 8 h at the default numerics) fitted on the local pool of two
workers to data made by masweep at other values (another seed, 3 % noise): the acceptance
case of the command ("a few minutes on two cores").  Reported: the wall time, the points
evaluated (each four seeds) and the scene runs per second, and the share of the workers'
time the engine used (runs x the engine's time for one run, measured alone beforehand, over
wall time x workers): what the design, search and emulator between batches cost.
(`run()`; `python -m benchmarks.calibration`; about five minutes.)
"""

import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.dask_overhead import DEFAULT_CAMPAIGN, machine_load
from model.engine import run_scene
from sweep.calibration.calibrate import calibrate, prepare
from sweep.campaign import base_scene, load_campaign

TRUTH = {"powder.Cu.fracture_strain": 0.11, "powder.Cu.cold_work_strain": 1.5}
FITS = ["powder.Cu.fracture_strain", "powder.Cu.cold_work_strain=0.5..3"]
WORKERS = 2
TARGET_S = 300.0  # "a few minutes"


def write_data(campaign, path: Path) -> Path:
    scene = base_scene(campaign, TRUTH)
    runs = [run_scene(scene.with_random(seed=99, replicate=r)) for r in range(2)]
    times = runs[0]["time"].values
    rng = np.random.default_rng(5)
    lines = ["time [h], d50 [um], hardness_mean [GPa]"]
    for i in range(1, len(times), 6):
        d50 = np.mean([ds["d50"].values[i] for ds in runs]) * 1e6
        hardness = np.mean([ds["hardness_mean"].values[i] for ds in runs]) / 1e9
        noise = 1 + 0.03 * rng.standard_normal(2)
        lines.append(f"{times[i] / 3600:.6g}, {d50 * noise[0]:.6g}, {hardness * noise[1]:.6g}")
    path.write_text("\n".join(lines) + "\n")
    return path


def engine_seconds(campaign) -> float:
    scene = base_scene(campaign)
    run_scene(scene)  # warm-up: the kernel's build, the imports
    seconds = []
    for r in range(3):
        start = time.perf_counter()
        run_scene(scene.with_random(replicate=r))
        seconds.append(time.perf_counter() - start)
    return statistics.median(seconds)


def run() -> dict:
    load_before = machine_load()
    campaign = load_campaign(DEFAULT_CAMPAIGN)
    with tempfile.TemporaryDirectory(prefix="masweep-bench-") as folder:
        folder = Path(folder)
        data = write_data(campaign, folder / "data.csv")
        engine = engine_seconds(campaign)
        plan = prepare(campaign, FITS, [data], [], seeds=4)
        start = time.perf_counter()
        result = calibrate(plan, folder / "out", scheduler="processes", workers=WORKERS)
        wall = time.perf_counter() - start
    points = len(result.estimate.evaluations)
    runs = result.computed
    summary = {
        "wall_s": wall,
        "points": points,
        "runs": runs,
        "evaluations_per_second": points / wall,
        "runs_per_second": runs / wall,
        "engine_s_per_run": engine,
        "engine_share": runs * engine / (wall * WORKERS),
        "target_s": TARGET_S,
        "ok": wall <= TARGET_S,
        "load_per_core": load_before,
    }
    print(f"calibrate, two constants of the default scene, {WORKERS} workers:")
    print(
        f"  {wall:.0f} s for {points} points ({runs} runs of {engine:.2f} s each alone): "
        f"{summary['evaluations_per_second']:.2f} points/s, {summary['runs_per_second']:.2f} "
        f"runs/s; the engine used {100 * summary['engine_share']:.0f} % of the workers' time; "
        f"target <= {TARGET_S:g} s: {'ok' if summary['ok'] else 'MISSED'}"
    )
    if load_before > 0.5:
        print(f"  warning: the machine was busy (load {load_before:.1f} per core)")
    return summary


if __name__ == "__main__":  # the pool's workers are spawned: they import this file
    run()
