"""Eqs. 17-22 and the event shape rules (model.physics.geometry): hand values, limits, conservation."""

import numpy as np
import pytest

from model.physics.geometry import (
    SHAPE_FACTOR_FLOOR,
    deformed_shape_factor,
    fractured_shape,
    limit_shape_factor,
    minor_axis_ratio,
    semi_axes,
    shape_after_approach,
    shape_after_strain,
    spheroid_volume,
    surface_area,
    thinnest_shape_factor,
    volume_equivalent_radius,
    welded_shape,
)


def spheroid_area_by_quadrature(major, minor, points=4001):
    """Surface of revolution of x = c sin t, y = b cos t: S = 4 pi int c sin t ds (smooth in t)."""
    t = np.linspace(0.0, np.pi / 2, points)
    integrand = major * np.sin(t) * np.sqrt((major * np.cos(t)) ** 2 + (minor * np.sin(t)) ** 2)
    h = t[1] - t[0]
    simpson = (
        h
        / 3
        * (integrand[0] + integrand[-1] + 4 * integrand[1:-1:2].sum() + 2 * integrand[2:-1:2].sum())
    )
    return 4 * np.pi * simpson


def area_by_artanh(radius, f):
    """Eq. 22 written with artanh: ln((1+e)/(1-e)) = 2 artanh(e), for 0 < f < 1."""
    e = np.sqrt(1.0 - f * f)
    return np.pi * radius**2 / f ** (2 / 3) * (2.0 + f**2 * 2.0 * np.arctanh(e) / e)


def volume_of(radius, shape):
    b, c = semi_axes(radius, shape)
    return spheroid_volume(c, b)


# --- Eqs. 17-21 ---------------------------------------------------------------------------


def test_spheroid_volume_by_hand():
    # (4 pi / 3) c^2 b with c = 3, b = 1: 12 pi
    assert spheroid_volume(3.0, 1.0) == pytest.approx(12 * np.pi)


def test_volume_equivalent_radius_by_hand():
    assert volume_equivalent_radius(2.0, 2.0) == pytest.approx(2.0)  # a sphere
    assert volume_equivalent_radius(3.0, 1.0) == pytest.approx(9 ** (1 / 3))  # (9 * 1)^(1/3)


def test_semi_axes_by_hand():
    # R_p = 2, f = 1/8: b = 2 (1/8)^(2/3) = 0.5, c = 2 (1/8)^(-1/3) = 4
    b, c = semi_axes(2.0, 0.125)
    assert b == pytest.approx(0.5) and c == pytest.approx(4.0)
    assert b / c == pytest.approx(0.125)
    assert volume_equivalent_radius(c, b) == pytest.approx(2.0)


def test_minor_axis_ratio_by_hand():
    assert minor_axis_ratio(0.25) == pytest.approx(0.75)


def test_deformed_shape_factor_by_hand():
    # (1/4)^1.5 * 0.8 = 0.125 * 0.8 = 0.1
    assert deformed_shape_factor(0.8, 0.25) == pytest.approx(0.1)


def test_eq_19_is_flattening_at_constant_volume():
    # thin b by 0.4 at fixed volume: c grows by 0.4^-1/2, so b/c changes by 0.4^1.5
    b, c = 0.3, 1.0
    b_new = 0.4 * b
    c_new = np.sqrt(c**2 * b / b_new)
    assert deformed_shape_factor(b / c, 0.4) == pytest.approx(b_new / c_new, rel=1e-14)


def test_shape_after_approach_by_hand():
    # alpha/h0 = 0.75 -> b_f/b_i = 0.25 -> f = 0.8 * 0.125 = 0.1
    assert shape_after_approach(0.8, 0.75) == pytest.approx(0.1)


def test_shape_after_strain_is_eq_21_through_eq_4():
    # eps = ln 4 <-> 1 - alpha/h0 = 1/4: f = 0.8 * 4^-1.5 = 0.1
    result = shape_after_strain(0.8, np.log(4.0))
    assert result.value == pytest.approx(0.1, rel=1e-12) and not result.clamped


def test_shape_after_strain_held_at_the_floor_and_reported():
    result = shape_after_strain(np.array([1e-6, 0.5]), np.array([1.0, 0.0]))
    np.testing.assert_allclose(result.value, [SHAPE_FACTOR_FLOOR, 0.5])
    np.testing.assert_array_equal(result.clamped, [True, False])


def test_limit_shape_factor():
    result = limit_shape_factor(np.array([0.0, 1e-9, SHAPE_FACTOR_FLOOR, 0.3]))
    np.testing.assert_array_equal(result.value, [1e-6, 1e-6, 1e-6, 0.3])
    np.testing.assert_array_equal(result.clamped, [True, True, False, False])


# --- weld and fracture shape rules (Section VII, docs/sources.md 1.3) ----------------------


def test_weld_of_equal_particles_is_the_papers_rule():
    # equal particles are exact in the paper: minor axes add, major kept, so f doubles
    radius, shape = welded_shape(1.0, 0.1, 1.0, 0.1)
    assert radius == pytest.approx(2 ** (1 / 3))
    assert shape == pytest.approx(0.2)
    b, c = semi_axes(radius, shape)
    b0, c0 = semi_axes(1.0, 0.1)
    assert b == pytest.approx(2 * b0) and c == pytest.approx(c0)


def test_weld_of_unequal_particles_conserves_volume_and_adds_minor_axes():
    r1, f1, r2, f2 = 1.0, 0.3, 0.5, 0.7
    radius, shape = welded_shape(r1, f1, r2, f2)
    assert radius**3 == pytest.approx(1.0 + 0.125, rel=1e-14)
    assert volume_of(radius, shape) == pytest.approx(
        volume_of(r1, f1) + volume_of(r2, f2), rel=1e-12
    )
    b, _ = semi_axes(radius, shape)
    assert b == pytest.approx(semi_axes(r1, f1)[0] + semi_axes(r2, f2)[0], rel=1e-12)


def test_weld_of_two_spheres_reverses_the_axes():
    # b = 2, R' = 2^(1/3): (b/R')^1.5 = (2^(2/3))^1.5 = 2 > 1, reversed to 1/2
    radius, shape = welded_shape(1.0, 1.0, 1.0, 1.0)
    assert radius == pytest.approx(2 ** (1 / 3)) and shape == pytest.approx(0.5)


def test_weld_of_a_layer_of_count_particles():
    radius, _ = welded_shape(1.0, 0.2, 0.1, 1.0, count=30.0)
    assert radius**3 == pytest.approx(1.0 + 30 * 1e-3, rel=1e-14)


def test_fracture_halves_the_volume_and_keeps_the_minor_axis():
    radius, shape = fractured_shape(1.0, 0.1)
    assert shape == pytest.approx(np.sqrt(2) * 0.1)  # f -> sqrt(2) f
    assert 2 * volume_of(radius, shape) == pytest.approx(volume_of(1.0, 0.1), rel=1e-12)
    assert semi_axes(radius, shape)[0] == pytest.approx(semi_axes(1.0, 0.1)[0], rel=1e-12)
    # the major axis falls by sqrt(2), not the paper's 2 (which would lose half the volume)
    assert semi_axes(radius, shape)[1] == pytest.approx(semi_axes(1.0, 0.1)[1] / np.sqrt(2))


def test_fracture_of_a_near_sphere_reverses_the_axes():
    # sqrt(2) * 0.9 = 1.27279 > 1 -> 1 / 1.27279 = 0.785674
    _, shape = fractured_shape(1.0, 0.9)
    assert shape == pytest.approx(0.785674, rel=1e-6)


# --- Eq. 22 -------------------------------------------------------------------------------


def test_surface_area_of_a_sphere_is_exact():
    result = surface_area(2.0, 1.0)
    assert result.value == pytest.approx(4 * np.pi * 4.0, rel=1e-15) and not result.clamped


@pytest.mark.parametrize("shape", [0.02, 0.3, 0.7, 0.95])
def test_surface_area_against_quadrature(shape):
    b, c = semi_axes(1.5, shape)
    assert surface_area(1.5, shape).value == pytest.approx(
        spheroid_area_by_quadrature(c, b), rel=1e-9
    )


@pytest.mark.parametrize("shape", [1 - 1e-15, 1 - 1e-12, 1 - 1e-8, 1 - 5e-5, 0.99995, 0.9999])
def test_surface_area_near_the_sphere_series(shape):
    # hand series: S = 4 pi R^2 (1 + (2/45) e^4 + O(e^6)), e^2 = 1 - f^2
    e2 = (1 - shape) * (1 + shape)
    expected = 4 * np.pi * (1 + 2 / 45 * e2**2)
    assert surface_area(1.0, shape).value == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("e", [0.0099, 0.00999999, 0.01, 0.01000001, 0.0101, 0.05])
def test_surface_area_across_the_series_switch(e):
    # the kernel switches from the series to the log at e = 1e-2; both sides match artanh
    shape = np.sqrt(1 - e * e)
    assert surface_area(1.0, shape).value == pytest.approx(area_by_artanh(1.0, shape), rel=1e-13)


@pytest.mark.parametrize("shape", [1e-3, 1e-4, 1e-5, SHAPE_FACTOR_FLOOR])
def test_surface_area_toward_the_floor_is_two_faces(shape):
    # f -> 0: S -> 2 pi R^2 f^(-2/3) (1 + f^2 ln(2/f)), the f^2 ln term vanishing
    flake = 2 * np.pi * shape ** (-2 / 3)
    result = surface_area(1.0, shape)
    assert result.value == pytest.approx(flake * (1 + shape**2 * np.log(2 / shape)), rel=1e-10)
    assert result.value == pytest.approx(flake, rel=1e-5)
    assert not result.clamped


@pytest.mark.parametrize("shape", [0.0, 1e-12, 0.5 * SHAPE_FACTOR_FLOOR])
def test_surface_area_below_the_floor_is_held_and_reported(shape):
    result = surface_area(1.0, shape)
    floor = 2 * np.pi * SHAPE_FACTOR_FLOOR ** (-2 / 3)
    assert result.value == pytest.approx(floor, rel=1e-10) and result.clamped


def test_surface_area_vectorised():
    shapes = np.array([1.0, 0.5, 1e-9])
    result = surface_area(np.array([1.0, 2.0, 1.0]), shapes)
    np.testing.assert_allclose(
        result.value[:2], [4 * np.pi, 4 * area_by_artanh(1.0, 0.5)], rtol=1e-12
    )
    np.testing.assert_array_equal(result.clamped, [False, False, True])


def test_a_fragment_of_a_share_keeps_the_minor_axis_and_its_volume():
    # a share u: R -> u^(1/3) R and f -> f / u^(1/2) (b kept): u = 0.2, f = 0.1
    radius, shape = fractured_shape(1.0, 0.1, 0.2)
    assert radius == pytest.approx(0.2 ** (1 / 3))
    assert shape == pytest.approx(0.1 / 0.2**0.5)
    b_before, _ = semi_axes(1.0, 0.1)
    b_after, _ = semi_axes(radius, shape)
    assert b_after == pytest.approx(b_before)


def test_the_two_shares_of_a_fracture_hold_the_parents_volume():
    first, _ = fractured_shape(2.0, 0.3, 0.35)
    second, _ = fractured_shape(2.0, 0.3, 0.65)
    assert first**3 + second**3 == pytest.approx(2.0**3)


def test_the_thinnest_shape_factor_is_the_flake_of_that_thickness():
    # R = 1 um, t = 0.2 um: t / 2R = 0.1, f = 0.1^1.5 = 0.0316..., and Eq. 18 gives 2b = t back
    shape = thinnest_shape_factor(1e-6, 0.2e-6)
    assert shape == pytest.approx(0.1**1.5, rel=1e-15)
    minor, _ = semi_axes(1e-6, shape)
    assert 2 * minor == pytest.approx(0.2e-6, rel=1e-12)
    # a particle finer than the thickness is no flake at all: the sphere
    np.testing.assert_array_equal(thinnest_shape_factor(np.array([1e-7, 0.1e-6]), 0.2e-6), 1.0)
