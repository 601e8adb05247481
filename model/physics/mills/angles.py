"""The impact angles of caught collisions, as the engine draws them (effect `impact_angle`).

An oblique collision's approach is Eq. 1's times Eq. A20's factor f(theta) = cos theta
(1 + 3C^2 tan^2 theta)^(1/4) (`collision.oblique_approach_factor`, the tangent slip-limited),
so its deformed zone, pi r0^2 = pi R alpha0 f, and the powder it traps are f times a head-on
one's.  As for speeds (speeds.py): the catch rate takes the mean zone factor <f> over the
mill's collisions, and a caught collision's angle follows the mill's angles weighted by f.

"fixed": every collision at mill.impact_angle, <f> = f(theta).  "isotropic": impact
parameters uniform over the cross-section, so x = sin^2 theta is uniform over collisions
and has density f(x) / <f> over caught ones.  Its inverse CDF is held as x at the
TABLE_SIZE + 1 probabilities j / TABLE_SIZE; a caught pair with draw u takes the linear
interpolation at u (`caught_angles`), on both kernels alike.  One draw per pair, as before
the weighting: the stream is read as it always was, whatever the scheduler, and unlike
equally likely atoms the table keeps the near head-on angles at which welds happen
(docs/model.md 4.12).
"""

import functools

import numpy as np

from model.physics.collision import PLASTIC_COMPLIANCE_RATIO, oblique_approach_factor

#: Intervals of the inverse-CDF table (a power of two: u TABLE_SIZE is exact).
TABLE_SIZE = 1024
#: Cells in x of the quadrature of the CDF, and the Gauss-Legendre nodes in each.
CELLS = 2**16
NODES = 4


def zone_factor(theta, friction) -> np.ndarray:
    """f(theta) of Eq. A20 with the slip-limited tangent: the zone of an oblique collision
    over a head-on one's."""
    return oblique_approach_factor(theta, PLASTIC_COMPLIANCE_RATIO, friction)


def mean_zone_factor(mill) -> float:
    """<f> over the mill's collisions: the catch rate's factor (docs/model.md 3.1)."""
    if mill.impact_angle_distribution == "fixed":
        return float(zone_factor(mill.impact_angle, mill.friction_coefficient))
    return _isotropic(float(mill.friction_coefficient))[0]


def caught_angle_table(mill) -> np.ndarray | None:
    """sin^2 theta of caught collisions at the probabilities j / TABLE_SIZE (read-only);
    None where every collision is at the fixed angle."""
    if mill.impact_angle_distribution == "fixed":
        return None
    return _isotropic(float(mill.friction_coefficient))[1]


def caught_angles(table: np.ndarray, draws) -> np.ndarray:
    """theta (rad) of caught collisions with uniform draws in [0, 1): the table's inverse
    CDF, interpolated linearly in sin^2 theta (kernel.c's caught_angle mirrors it)."""
    scaled = np.asarray(draws, dtype=float) * (len(table) - 1)
    j = scaled.astype(np.int64)
    x = table[j] + (scaled - j) * (table[j + 1] - table[j])
    return np.arcsin(np.sqrt(x))


@functools.lru_cache(maxsize=64)
def _isotropic(friction: float) -> tuple[float, np.ndarray]:
    """<f> over x = sin^2 theta uniform, and the f-weighted inverse-CDF table.

    The CDF is integrated over CELLS equal cells in x, NODES-point Gauss-Legendre in each
    (f is smooth but for the kink where slip begins and its root at x = 1), and inverted
    linearly between the cells' edges: the mean and the table's probabilities are within
    3e-9 of the closed form (tests/physics/test_angles.py).  Between the table's entries
    the interpolation is within 4e-7 of the law's CDF up to u = 0.9 and 3e-5 up to 0.999;
    in the last interval, the most grazing 0.1 % of the caught, where the density vanishes,
    within 1.5e-4.
    """
    nodes, weights = np.polynomial.legendre.leggauss(NODES)
    edges = np.linspace(0.0, 1.0, CELLS + 1)
    half = 0.5 / CELLS
    x = (edges[:-1, None] + half) + half * nodes[None, :]
    factor = zone_factor(np.arcsin(np.sqrt(x)), friction)
    cumulative = np.concatenate(([0.0], np.cumsum(half * np.sum(factor * weights, axis=1))))
    mean = float(cumulative[-1])
    table = np.interp(np.linspace(0.0, mean, TABLE_SIZE + 1), cumulative, edges)
    table[0], table[-1] = 0.0, 1.0
    table.flags.writeable = False
    return mean, table
