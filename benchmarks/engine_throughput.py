"""Engine throughput on the full-effect Cu scene, beside a reference numpy kernel.

The reference kernel is a single numpy pass doing the same number of transcendental
operations per particle-impact as the engine, over arrays of the same size as the
engine's per-step arrays.  The count is measured, not estimated: every transcendental
numpy call the engine makes is counted by the elements it processes.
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


class _Steps:
    """Records the number of particles caught per step."""

    def __init__(self, engine):
        self.sizes = []
        step = engine._step

        def recorded(t, dt, p, coating):
            before = engine.tally["impacts"]
            step(t, dt, p, coating)
            self.sizes.append((engine.tally["impacts"] - before) / engine.pop.weight)

        engine._step = recorded


def measure_engine(particles: int, repeats: int = 3) -> dict:
    scene = full_effect_cu_scene(particles)
    with counting_transcendentals() as counts:
        engine = Engine(scene)
        steps = _Steps(engine)
        engine.run()
    impacts = float(np.sum(steps.sizes))
    times = []
    for _ in range(repeats):
        engine = Engine(scene)
        start = time.perf_counter()
        engine.run()
        times.append(time.perf_counter() - start)
    return {
        "particle_impacts": impacts,
        "seconds": min(times),
        "transcendental_per_impact": counts["elements"] / impacts,
        "mean_step_size": impacts / len(steps.sizes),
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
    engine = measure_engine(particles)
    operations = int(round(engine["transcendental_per_impact"]))
    per_element = measure_kernel(int(engine["mean_step_size"]), operations)
    throughput = engine["particle_impacts"] / engine["seconds"]
    kernel = 1.0 / per_element
    result = {
        "particles": particles,
        "particle_impacts_per_second": throughput,
        "kernel_particle_impacts_per_second": kernel,
        "transcendental_per_impact": engine["transcendental_per_impact"],
        "ratio_to_kernel": kernel / throughput,
    }
    print(f"engine: full-effect Cu scene, {particles} particles, one core")
    print(
        f"  {throughput:.3g} particle-impacts/s "
        f"({engine['transcendental_per_impact']:.1f} transcendental operations per particle-impact)"
    )
    print(
        f"  reference kernel ({operations} transcendental passes over {int(engine['mean_step_size'])} "
        f"elements): {kernel:.3g} /s; ratio {result['ratio_to_kernel']:.1f}"
    )
    return result
