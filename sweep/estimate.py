"""What a campaign will cost to run: seconds on one core, estimated before anything runs.

`model.engine.engine.expected_cost` counts a scene's particle-impacts at its initial catch
rate, plus, on the numpy kernel, the fixed cost of its time steps (4000 particle-impacts a
step).  The rates that turn it into seconds are the benchmarks' (README, Performance; one
core of the machine they ran on): the compiled kernel does about 2e7 particle-impacts per
second; the numpy kernel about 2e6 at the default numerics, where the steps' fixed cost is
four fifths of expected_cost, so about 1e7 of expected_cost per second.  Every scene adds
about 20 ms of scheduling and writing (benchmarks: 10 to 15 ms).

The estimate assumes the compiled kernel wherever a scene allows it, and is rough, within
about a factor of two: the catch rate changes as the powder hardens and flattens.
tests/cli/test_total_work.py holds it to that for the Table A1 scene, against the times the
accuracy study measured (README: 0.49 s compiled, 4.6 s numpy).
"""

from model.engine.compiled.gate import unsupported
from model.engine.engine import expected_cost
from sweep.campaign import Campaign

COMPILED_RATE = 2e7  # expected_cost per second, compiled kernel
NUMPY_RATE = 1e7  # expected_cost per second, numpy kernel
PER_SCENE = 0.02  # s of dask and netCDF work per scene

#: `masweep run` asks before starting a campaign estimated above this (or needs --yes).
CONFIRM_CORE_HOURS = 10.0


def scene_seconds(scene) -> float:
    numpy_kernel = scene.numerics.kernel == "numpy" or unsupported(scene) is not None
    return expected_cost(scene) / (NUMPY_RATE if numpy_kernel else COMPILED_RATE) + PER_SCENE


def campaign_seconds(campaign: Campaign) -> float:
    """Core-seconds for every distinct scene of the campaign."""
    scenes = {entry.id: entry.scene for entry in campaign.scenes}
    return sum(scene_seconds(scene) for scene in scenes.values())


def describe(seconds: float) -> str:
    """'40 s', '12 min', '3.2 h', '1.1e+05 years' of one core."""
    for unit, size in (("years", 3.15576e7), ("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= size:
            return f"{seconds / size:.2g} {unit}"
    return f"{seconds:.2g} s"


def summary(seconds: float) -> str:
    return (
        f"estimated {describe(seconds)} of computing on one core "
        "(the compiled kernel where a scene allows it; within about a factor of two)"
    )
