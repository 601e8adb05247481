"""The zone-weighted law of isotropic impact angles, worked out by hand (C = 2/3).

Over collisions x = sin^2 theta is uniform in [0, 1) (impact parameters uniform over the
cross-section).  Eq. A20's factor f = cos theta (1 + 3C^2 t^2)^(1/4), with t = tan theta
until the balls slip, at t = mu/C, i.e. x_s = (mu/C)^2 / (1 + (mu/C)^2):

- below x_s, cos^2 = 1 - x and tan^2 = x / (1 - x), so with 3C^2 = 4/3
  f^4 = (1 - x)^2 (1 + (4/3) x / (1 - x)) = (1 - x)(1 + x/3) = y (4 - y) / 3, y = 1 - x;
- beyond, f = (1 - x)^(1/2) (1 + 3 mu^2)^(1/4).

So the caught law's cumulative weight is, for x <= x_s,

    W(x) = (4/3)^(1/4) int_{1-x}^1 y^(1/4) (1 - y/4)^(1/4) dy
         = (4/3)^(1/4) sum_n binom(1/4, n) (-1/4)^n (1 - (1-x)^(n+5/4)) / (n + 5/4)

(the binomial series, converging as 4^-n), and beyond x_s
W(x_s) + (2/3)(1 + 3 mu^2)^(1/4) ((1 - x_s)^(3/2) - (1 - x)^(3/2)).  <f> = W(1).
Inverting f below x_s: (1 - x)(1 + x/3) = f^4 gives x = (4 - 3 f^4)^(1/2) - 1.
"""

import math

import numpy as np

TERMS = 40  # 4^-40: far below double precision


def _binomial(a: float, n: int) -> float:
    out = 1.0
    for k in range(n):
        out *= (a - k) / (k + 1)
    return out


def slip_onset(friction: float) -> float:
    """x_s = sin^2 of the angle at which the balls begin to slip."""
    if math.isinf(friction):
        return 1.0
    ratio = (friction / (2.0 / 3.0)) ** 2
    return ratio / (1.0 + ratio)


def _below_slip(x):
    y = 1.0 - np.asarray(x, dtype=float)
    series = sum(
        _binomial(0.25, n) * (-0.25) ** n * (1.0 - y ** (n + 1.25)) / (n + 1.25)
        for n in range(TERMS)
    )
    return (4.0 / 3.0) ** 0.25 * series


def cumulative_weight(x, friction: float):
    """W(x) = int_0^x f dx' over x' = sin^2 theta uniform."""
    x = np.asarray(x, dtype=float)
    onset = slip_onset(friction)
    slipping = math.isfinite(friction)
    scale = (1.0 + 3.0 * friction**2) ** 0.25 if slipping else 0.0
    beyond = _below_slip(onset) + (2.0 / 3.0) * scale * (
        (1.0 - onset) ** 1.5 - np.clip(1.0 - x, 0.0, None) ** 1.5
    )
    return np.where(x <= onset, _below_slip(np.minimum(x, onset)), beyond)


def mean_factor(friction: float) -> float:
    """<f> over isotropic collisions."""
    return float(cumulative_weight(1.0, friction))


def caught_cdf(x, friction: float):
    """P(sin^2 theta <= x) over caught collisions: W(x) / W(1)."""
    return cumulative_weight(x, friction) / mean_factor(friction)


def x_of_factor(f, friction: float):
    """sin^2 theta of the collision whose factor is f (f falls with x: one x for each f)."""
    f = np.asarray(f, dtype=float)
    onset = slip_onset(friction)
    below = np.sqrt(np.maximum(4.0 - 3.0 * f**4, 0.0)) - 1.0
    if math.isinf(friction):
        return below
    beyond = 1.0 - f**2 / math.sqrt(1.0 + 3.0 * friction**2)
    return np.where(below <= onset, below, beyond)
