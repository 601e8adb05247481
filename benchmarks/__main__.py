"""`make bench`: every benchmark, then one JSON line with the headline figures.

Each benchmark measures its ratios side by side within one run, because these machines
are noisy; absolute times are for orientation only.
"""

import json

from benchmarks import calibration, dask_overhead, engine_throughput, memory

#: What the summary line gives of each shipped campaign's first scene.
SCENE_KEYS = (
    "kernel",
    "particle_impacts_per_second",
    "ratio_to_kernel",
    "stepping_share",
    "particle_impacts",
    "records",
)


def main() -> None:
    engine = engine_throughput.run()
    print()
    pool = dask_overhead.run()
    print()
    mem = memory.run()
    print()
    fit = calibration.run()
    summary = {
        "particle_impacts_per_second": engine["particle_impacts_per_second"],
        "ratio_to_kernel": engine["ratio_to_kernel"],
        "scenes": {
            name: {key: scene[key] for key in SCENE_KEYS}
            for name, scene in engine["scenes"].items()
        },
        "dask_overhead_ms_per_scene": pool["overhead_ms_per_scene"],
        "parallel_efficiency_2_workers": pool["efficiency_2_workers"],
        "memory_growth_over_run": mem["growth"],
        "calibration_evaluations_per_second": fit["evaluations_per_second"],
        "calibration_runs_per_second": fit["runs_per_second"],
    }
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
