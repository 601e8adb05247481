"""Particle shape and surface area (Section VII, Eqs. 17-22) and the shape rules of events.

A particle is an oblate spheroid with major semi-axis c, minor semi-axis b (the axis of
revolution), shape factor f_s = b / c in (0, 1] and volume-equivalent radius R_p.

The weld and fracture rules of Section VII do not conserve volume as printed
(docs/sources.md 1.3).  `welded_shape` and `fractured_shape` keep the volume exactly
and agree with the paper wherever the paper is exact (equal particles welding).
"""

import numpy as np

from model.physics.bounds import Clamped

#: Smallest shape factor represented (b/c = 1e-6).  Eq. 22 is finite for every f_s > 0, but
#: repeated flattening without welds or fractures drives f_s below any physical flake.
SHAPE_FACTOR_FLOOR = 1e-6
#: Eccentricity below which Eq. 22's 2 atanh(e) / e is summed as a series (its 0/0 at e = 0).
SPHERE_SERIES_BELOW = 1e-2


def spheroid_volume(major, minor):
    """Eq. 17: V = (4 pi / 3) c^2 b."""
    return 4.0 * np.pi / 3.0 * np.square(major) * minor


def volume_equivalent_radius(major, minor):
    """R_p = (c^2 b)^(1/3), the radius of the sphere of equal volume."""
    return np.cbrt(np.square(major) * minor)


def semi_axes(radius, shape_factor):
    """Eq. 18: b = R_p f_s^(2/3), c = R_p f_s^(-1/3).  Returns (b, c)."""
    third = np.cbrt(shape_factor)
    return radius * np.square(third), radius / third


def minor_axis_ratio(approach_ratio):
    """Eq. 20: b_f / b_i = 1 - alpha(r) / h0."""
    return 1.0 - np.asarray(approach_ratio, dtype=float)


def deformed_shape_factor(shape_factor, minor_ratio):
    """Eq. 19: f_sf = (b_f / b_i)^1.5 f_si (volume conserved by the deformation)."""
    return np.power(minor_ratio, 1.5) * shape_factor


def shape_after_approach(shape_factor, approach_ratio):
    """Eq. 21: f_sf = (1 - alpha(r)/h0)^1.5 f_si."""
    return deformed_shape_factor(shape_factor, minor_axis_ratio(approach_ratio))


def limit_shape_factor(shape_factor) -> Clamped:
    """Hold a shape factor at SHAPE_FACTOR_FLOOR, reporting where that happened."""
    floored = shape_factor < SHAPE_FACTOR_FLOOR
    return Clamped(np.maximum(shape_factor, SHAPE_FACTOR_FLOOR), floored)


def thinnest_shape_factor(radius, thickness):
    """The shape factor below which a particle is thinner (2b) than `thickness`.

    Eq. 18's b = R_p f_s^(2/3) gives f_s >= (t / 2R_p)^1.5; 1 for a particle finer than t.
    Written as r sqrt(r), not r**1.5, so that kernel.c rounds it the same way.
    """
    ratio = np.minimum(thickness / (2.0 * radius), 1.0)
    return ratio * np.sqrt(ratio)


def shape_after_strain(shape_factor, strain) -> Clamped:
    """Eq. 21 in terms of Eq. 4's strain, 1 - alpha/h0 = e^-eps: f_sf = f_si e^(-1.5 eps)."""
    return limit_shape_factor(shape_factor * np.exp(-1.5 * np.asarray(strain, dtype=float)))


def _as_oblate(minor_over_radius):
    """Shape factor from b / R_p (f_s = (b/R_p)^1.5), with the axes reversed when b > c."""
    f = np.power(minor_over_radius, 1.5)
    return np.where(f > 1.0, 1.0 / np.maximum(f, 1.0), f)


def welded_shape(radius_1, shape_1, radius_2, shape_2, count=1.0):
    """Shape of a particle welded to `count` others side by side: (R_p, f_s) of the result.

    Section VII: the minor axes add and the major axis follows.  The volume is kept
    exactly (R^3 = R1^3 + count R2^3) and the major axis taken from it; if the summed
    minor axis exceeds the major one, the axes are reversed (f_s -> 1/f_s at the same
    volume).  count > 1 is a layer of small particles encapsulated at once (A-B-A); the
    engine welds pairs, count 1.
    """
    b1, _ = semi_axes(radius_1, shape_1)
    b2, _ = semi_axes(radius_2, shape_2)
    radius = np.cbrt(radius_1**3 + count * radius_2**3)
    return radius, _as_oblate((b1 + b2) / radius)


def fractured_shape(radius, shape_factor, share=None):
    """Shape of a fragment of a forging fracture holding `share` of the volume: (R_p, f_s).

    Section VII halves the major axis; to conserve volume the volume is split and the
    minor axis kept.  Halves (share None, the paper's two equal fragments): c -> c/sqrt(2)
    and f_s -> sqrt(2) f_s.  A share u: R_p -> u^(1/3) R_p, c -> u^(1/2) c and
    f_s -> f_s / u^(1/2) (axes reversed past 1).
    """
    fragment = radius / np.cbrt(2.0) if share is None else radius * np.cbrt(share)
    b, _ = semi_axes(radius, shape_factor)
    return fragment, _as_oblate(b / fragment)


def _oblate_area_term(shape_factor):
    """(f^2/e) ln((1+e)/(1-e)) of Eq. 22, stable at both ends of (0, 1].

    With (1+e)(1-e) = f^2 the log is 2 ln((1+e)/f), which stays finite as f -> 0.  Near
    the sphere (e -> 0) the ratio 2 atanh(e)/e is summed as a series (limit 2).
    """
    f = np.asarray(shape_factor, dtype=float)
    e = np.sqrt((1.0 - f) * (1.0 + f))
    near_sphere = e < SPHERE_SERIES_BELOW
    safe_e = np.maximum(e, SPHERE_SERIES_BELOW)
    ratio = 2.0 * np.log((1.0 + safe_e) / f) / safe_e
    if np.any(near_sphere):
        e2 = np.square(e[near_sphere]) if ratio.ndim else e * e
        series = 2.0 * (1.0 + e2 * (1.0 / 3 + e2 * (1.0 / 5 + e2 * (1.0 / 7 + e2 / 9))))
        if ratio.ndim:
            ratio[near_sphere] = series
        else:
            ratio = series
    return np.square(f) * ratio


def surface_area(radius, shape_factor) -> Clamped:
    """Eq. 22: S = (pi R_p^2 / f_s^(2/3)) [2 + (f_s^2 / e) ln((1+e)/(1-e))], e = (1 - f_s^2)^(1/2).

    Equals 4 pi R_p^2 for the sphere (f_s = 1) and tends to 2 pi R_p^2 f_s^(-2/3) (the two
    faces of a flake) as f_s -> 0.  Shape factors below SHAPE_FACTOR_FLOOR are held there.
    """
    f = limit_shape_factor(np.minimum(np.asarray(shape_factor, dtype=float), 1.0))
    third = np.cbrt(f.value)
    area = np.pi * np.square(radius) / np.square(third) * (2.0 + _oblate_area_term(f.value))
    return Clamped(area, f.clamped)
