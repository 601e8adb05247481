"""Effect `impact_angle` in the engine: an oblique collision traps powder in proportion to its
zone, f times a head-on one's (Eq. A20), so the catch rate carries the mill's mean <f> and
the caught angles follow the mill's weighted by f (docs/model.md 3.1, 3.3, 4.12).  The
factors are worked out by hand in tests/support/oblique.py and tests/physics/test_angles.py."""

import math

import numpy as np
import pytest
from support import oblique, scenes

from model.engine import Engine
from model.processes.impact_angles import ImpactAngles

HEAD_ON = ("deformation",)
OBLIQUE = ("deformation", "impact_angle")
ISOTROPIC = {"impact_angle_distribution": "isotropic", "friction_coefficient": "0.5"}
#: The planetary preset's angle: the balls slip (C tan 40 deg = 0.559 > mu = 0.5), so
#: f = cos 40 deg (1 + 3 mu^2)^(1/4) = 0.8810762 (tests/physics/test_angles.py).
FIXED_40 = {"impact_angle_distribution": "fixed", "impact_angle": "40 deg"}
F_40 = math.cos(math.radians(40.0)) * 1.75**0.25


def scene(effects, mill, time="1 s", particles=64, kernel="numpy", base_mill=scenes.TABLE_A1_MILL):
    return scenes.scene(
        time=time,
        effects=effects,
        mill=mill,
        particles=particles,
        numerics={"kernel": kernel},
        base_mill=base_mill,
    )


def initial_rate(s) -> float:
    engine = Engine(s)
    return float(engine.catch_rate(engine.coating_hardness()))


@pytest.mark.parametrize(
    ("mill", "factor"),
    [
        (ISOTROPIC, oblique.mean_factor(0.5)),  # 0.7395: the head-on rate overcounted 1.35 times
        (FIXED_40, F_40),  # 1.135 times
        ({**ISOTROPIC, "impact_velocity_distribution": "granular"}, oblique.mean_factor(0.5)),
        ({**ISOTROPIC, "friction_coefficient": "0"}, 2.0 / 3.0),
    ],
    ids=["isotropic", "fixed-40deg", "isotropic-granular-speeds", "isotropic-frictionless"],
)
def test_the_catch_rate_carries_the_mean_zone(mill, factor):
    # Speeds and angles are independent over collisions and the zone scales as s f, so the
    # mean trapped powder is <s> <f> = <f> times Eq. 1's at the mean speed.
    oblique_rate = initial_rate(scene(OBLIQUE, mill))
    assert oblique_rate / initial_rate(scene(HEAD_ON, mill)) == pytest.approx(factor, rel=1e-7)


@pytest.mark.parametrize("kernel", ["numpy", "compiled"])
@pytest.mark.parametrize(
    ("mill", "factor"), [(ISOTROPIC, None), (FIXED_40, F_40)], ids=["isotropic", "fixed-40deg"]
)
def test_both_kernels_catch_at_the_mean_zone(kernel, mill, factor):
    # Without hardening the coating's hardness, and so lambda, stays put: the expected
    # impacts per particle are lambda T, lambda the head-on rate times <f>.
    factor = oblique.mean_factor(0.5) if factor is None else factor
    head_on = initial_rate(scene(HEAD_ON, mill))
    seconds = 20.0 / head_on
    s = scene(OBLIQUE, mill, time=f"{seconds!r} s", kernel=kernel)
    engine = Engine(s)
    ds = engine.run()
    assert engine.kernel == kernel
    assert ds.impacts_per_particle.values[-1] == pytest.approx(20.0 * factor, rel=1e-9)
    assert 1.0 / ds.impact_interval.values[0] == pytest.approx(head_on * factor, rel=1e-9)


def caught_factors(s) -> np.ndarray:
    """The approach factor f of every caught collision of a numpy run of `s` (without welds
    or fractures nothing pairs: each caught particle is a collision of its own)."""
    engine = Engine(s)
    angles = next(p for p in engine.processes if isinstance(p, ImpactAngles))
    impact, seen = angles.impact, []

    def recording(ctx):
        impact(ctx)
        seen.append(np.array(ctx.values["approach_factor"], dtype=float))

    angles.impact = recording
    engine.run()
    assert not engine.pairing
    return np.concatenate(seen)


def test_caught_angles_follow_the_zone_weighted_law():
    """The empirical CDF of caught sin^2 theta against W(x)/<f> of tests/support/oblique.py.

    Tolerance: by the Dvoretzky-Kiefer-Wolfowitz inequality, the largest deviation of the
    empirical CDF of n independent draws exceeds eps with probability at most
    2 exp(-2 n eps^2); eps is set for 1e-6.  The unweighted law, x uniform, lies 0.11 away
    (at the onset of slip, x = 0.36, it has 0.36 against 0.469): the test tells them apart.
    """
    s = scene(OBLIQUE, ISOTROPIC, time=f"{20.0 / initial_rate(scene(OBLIQUE, ISOTROPIC))!r} s")
    factors = caught_factors(s.with_numerics(particles=4096))
    n = len(factors)
    assert n > 60_000
    x = np.sort(oblique.x_of_factor(factors, 0.5))
    below, above = np.arange(n) / n, np.arange(1, n + 1) / n

    def distance(cdf):
        return max(np.max(above - cdf), np.max(cdf - below))

    tolerance = math.sqrt(math.log(2.0 / 1e-6) / (2.0 * n))
    assert distance(oblique.caught_cdf(x, 0.5)) < tolerance
    assert distance(np.clip(x, 0.0, 1.0)) > 5 * tolerance  # the unweighted law, rejected
    # and the caught collisions' mean zone is <f^2>/<f>, above the mill's <f>
    assert np.mean(factors) > oblique.mean_factor(0.5) + 5 * np.std(factors) / math.sqrt(n)
