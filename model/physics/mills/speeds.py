"""The spread of impact speeds about their mean, as the engine draws them.

A collision at speed v traps powder in proportion to its deformed zone, pi R alpha0, and
alpha0 is proportional to v (Eq. 1), so a particle caught in a collision sees the speed
distribution weighted by v.  Each distribution is represented by ATOMS equally likely
values of s = v / <v> (<v> the mean over collisions, `mill.impact_velocity`) drawn from
that weighted distribution: an impact takes atoms[floor(u ATOMS)] for u uniform in [0, 1).
"""

import functools
import math

import numpy as np

from model.physics.mills import shaker

ATOMS = 1024
#: sigma of the Rayleigh distribution whose mean is 1: mean = sigma (pi/2)^(1/2).
RAYLEIGH_SIGMA = math.sqrt(2.0 / math.pi)


def caught_speed_atoms(mill) -> np.ndarray | None:
    """s = v/<v> of caught particles, ATOMS equally likely values; None when every impact
    is at the mean speed ('fixed')."""
    kind = mill.impact_velocity_distribution
    if kind == "fixed":
        return None
    if kind == "granular":
        return _granular_atoms()
    ratio = shaker.gap_ratio(mill.vial_length, mill.ball_radius, mill.stroke)
    return _shaker_atoms(round(ratio, 12), mill.restitution)


def mean_square_speed_factor(atoms) -> float:
    """<s^2> over collisions: with atoms weighted by s, it is the atoms' plain mean."""
    return 1.0 if atoms is None else float(np.mean(atoms))


@functools.lru_cache(maxsize=256)  # an engine asks three times (set-up, kernel, outputs)
def _shaker_atoms(gap_ratio: float, restitution: float) -> np.ndarray:
    """The atoms of a shaker's caught speeds (read-only: shared by every caller)."""
    speeds = shaker.impacts(gap_ratio, restitution).speeds
    atoms = _weighted_atoms(speeds / speeds.mean())
    atoms.flags.writeable = False
    return atoms


def _weighted_atoms(values: np.ndarray) -> np.ndarray:
    """Equally likely atoms of the distribution of `values` weighted by value (a step
    inverse CDF: every atom is one of the values)."""
    ordered = np.sort(values)
    cumulative = np.cumsum(ordered) / np.sum(ordered)
    probabilities = (np.arange(ATOMS) + 0.5) / ATOMS
    return ordered[np.minimum(np.searchsorted(cumulative, probabilities), len(ordered) - 1)]


@functools.cache  # the same for every scene (5 ms of erf): computed once, read-only
def _granular_atoms() -> np.ndarray:
    """Rayleigh speeds with mean 1, weighted by speed: the Maxwell (chi, 3 degrees)
    distribution of scale sigma, F(x) = erf(x/2^(1/2)) - (2/pi)^(1/2) x exp(-x^2/2)."""
    x = np.linspace(0.0, 8.0, 16001)
    erf = np.vectorize(math.erf)(x / math.sqrt(2.0))
    cdf = erf - math.sqrt(2.0 / math.pi) * x * np.exp(-(x**2) / 2.0)
    probabilities = (np.arange(ATOMS) + 0.5) / ATOMS
    atoms = RAYLEIGH_SIGMA * np.interp(probabilities, cdf, x)
    atoms.flags.writeable = False
    return atoms


def reduced_mass(mill, ball_mass: float) -> float:
    """Shakers and planetary mills throw a ball at the vial (mass m); attritor balls meet
    each other (m/2)."""
    return ball_mass / 2.0 if mill.type == "attritor" else ball_mass
