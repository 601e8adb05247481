"""Engine throughput on the full-effect Cu scene, beside a reference numpy kernel.

The reference kernel is a single numpy pass doing the same number of transcendental
operations per particle-impact as the engine, over arrays of the same size as the
engine's per-step arrays.  The count is measured, not estimated: every transcendental
numpy call the numpy engine makes is counted by the elements it processes.  The
throughput reported is the default (compiled) kernel's; the numpy kernel's is shown
beside it.
"""

import contextlib
import time

import dask.array  # noqa: F401  (binds numpy's ufuncs before they are wrapped for counting)
import numpy as np

from model.engine import Engine
from model.scene import build_scene

TRANSCENDENTAL = (
    "exp",
    "expm1",
    "log",
    "log1p",
    "power",
    "sqrt",
    "cbrt",
    "sin",
    "cos",
    "tan",
    "arcsin",
)


def full_effect_cu_scene(particles: int, milling_time: str = "2 h"):
    return build_scene(
        {
            "milling_time": milling_time,
            "output_interval": "10 min",
            "effects": ["deformation", "hardening", "welding", "fracture", "lamellae"],
            "mill": {"preset": "spex-8000"},
            "powder": [{"material": "Cu", "particle_radius": "25 um", "hardness_law": "voce"}],
            "numerics": {"particles": particles},
        },
        seed=1,
    )


@contextlib.contextmanager
def counting_transcendentals():
    """Count the array elements passed through numpy's transcendental functions."""
    counts = {"elements": 0}
    originals = {name: getattr(np, name) for name in TRANSCENDENTAL}

    def wrap(function):
        def counted(*args, **kwargs):
            counts["elements"] += int(np.size(args[0]))
            return function(*args, **kwargs)

        return counted

    for name, function in originals.items():
        setattr(np, name, wrap(function))
    try:
        yield counts
    finally:
        for name, function in originals.items():
            setattr(np, name, function)


def measure_engine(particles: int, kernel: str, repeats: int = 3) -> dict:
    """Best-of-`repeats` throughput of one kernel, and the numpy path's transcendental count.

    The count comes from the numpy kernel (the compiled one calls C, which numpy cannot
    see); both kernels take the same steps over the same particles (tests/test_compiled.py).
    """
    with counting_transcendentals() as counts:
        reference = Engine(full_effect_cu_scene(particles).with_numerics(kernel="numpy"))
        reference.run()
    scene = full_effect_cu_scene(particles).with_numerics(kernel=kernel)
    times = []
    for _ in range(repeats):
        engine = Engine(scene)
        start = time.perf_counter()
        engine.run()
        times.append(time.perf_counter() - start)
    impacts = float(engine.particle_impacts)
    return {
        "particle_impacts": impacts,
        "seconds": min(times),
        "transcendental_per_impact": counts["elements"] / reference.particle_impacts,
        "mean_step_size": impacts / engine.steps,
    }


def measure_kernel(size: int, operations: int, repeats: int = 200) -> float:
    """Seconds per element of a numpy pass doing `operations` transcendental calls."""
    rng = np.random.default_rng(0)
    x = rng.uniform(0.5, 1.5, size)
    out = np.empty(size)
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        np.copyto(out, x)
        for k in range(operations):
            (np.log if k % 2 == 0 else np.exp)(out, out=out)
        best = min(best, time.perf_counter() - start)
    return best / size


def run(particles: int = 4096) -> dict:
    engine = measure_engine(particles, "compiled")
    numpy_engine = measure_engine(particles, "numpy", repeats=1)
    operations = int(round(engine["transcendental_per_impact"]))
    per_element = measure_kernel(int(engine["mean_step_size"]), operations)
    throughput = engine["particle_impacts"] / engine["seconds"]
    numpy_throughput = numpy_engine["particle_impacts"] / numpy_engine["seconds"]
    kernel = 1.0 / per_element
    result = {
        "particles": particles,
        "particle_impacts_per_second": throughput,
        "numpy_particle_impacts_per_second": numpy_throughput,
        "kernel_particle_impacts_per_second": kernel,
        "transcendental_per_impact": engine["transcendental_per_impact"],
        "ratio_to_kernel": kernel / throughput,
    }
    print(f"engine: full-effect Cu scene, {particles} particles, one core")
    print(
        f"  compiled kernel (the default): {throughput:.3g} particle-impacts/s "
        f"({engine['transcendental_per_impact']:.1f} transcendental operations per particle-impact)"
    )
    print(f"  numpy kernel (the reference): {numpy_throughput:.3g} particle-impacts/s")
    print(
        f"  reference kernel ({operations} transcendental passes over {int(engine['mean_step_size'])} "
        f"elements): {kernel:.3g} /s; ratio {result['ratio_to_kernel']:.1f}"
    )
    return result
