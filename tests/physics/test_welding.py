"""Eqs. 5-9 (model.physics.welding) against hand-worked values, printed constants and Appendix A."""

import numpy as np
import pytest

from model.physics.collision import effective_stress, normal_stress, tangential_stress
from model.physics.geometry import surface_area
from model.physics.welding import (
    MATCHING_CONSTANT,
    beyond_rounding,
    dispersoid_area_fraction,
    elastic_recovery_force,
    exposed_fraction,
    interface_dispersoid_fraction,
    shear_force,
    weld_area,
    weld_force,
    weld_holds,
    weld_strength,
)


def test_matching_constant_is_mohamed_and_washburn():
    assert MATCHING_CONSTANT == 0.75  # "J lies between 0.7 and 0.8 ... We use J = 0.75"


def test_exposed_fraction_by_hand():
    # (4 - 3) / 4
    assert exposed_fraction(3.0, 4.0) == pytest.approx(0.25)
    assert exposed_fraction(4.0, 3.0) == 0.0  # a shrinking surface bares nothing


def test_exposed_fraction_of_a_flattened_sphere():
    # sphere 4 pi R^2 flattened to f = 0.5 (Eq. 22 by hand): e = 0.866025,
    # ln((1+e)/(1-e)) = 2.633916, f^2/e = 0.288675 -> bracket 2 + 0.760346 = 2.760346,
    # f^(-2/3) = 1.587401 -> S = pi * 4.381776 = 4 pi * 1.095444
    before = surface_area(1.0, 1.0).value
    after = surface_area(1.0, 0.5).value
    assert after == pytest.approx(4 * np.pi * 1.095444, rel=1e-6)
    assert exposed_fraction(before, after) == pytest.approx(1 - 1 / 1.095444, rel=1e-5)


def test_dispersoid_area_fraction_by_hand():
    # n_d r_d^2 / r_p^2 = 4 * 1 / 16
    assert dispersoid_area_fraction(4.0, 1.0, 4.0) == pytest.approx(0.25)


def test_interface_dispersoid_fraction_by_hand():
    # 1 - (1 - 0.2)(1 - 0.5) = 0.6; one clean face leaves the other's share
    assert interface_dispersoid_fraction(0.2, 0.5) == pytest.approx(0.6)
    assert interface_dispersoid_fraction(0.0, 0.3) == pytest.approx(0.3)


def test_weld_area_by_hand():
    # pi r_p^2 J x^2 = pi * 4 * 0.75 * 0.16 = 0.48 pi
    result = weld_area(2.0, 0.4, 0.4)
    assert result.value == pytest.approx(0.48 * np.pi) and not result.clamped
    # with dispersoids covering 0.1: pi * 4 * (0.12 - 0.1) = 0.08 pi
    assert weld_area(2.0, 0.4, 0.4, 0.1).value == pytest.approx(0.08 * np.pi)


def test_weld_area_uses_the_product_of_the_two_exposed_fractions():
    # J x1 x2 = 0.75 * 0.2 * 0.8 = 0.12, pi r_p^2 with r_p = 1
    assert weld_area(1.0, 0.2, 0.8).value == pytest.approx(0.12 * np.pi)


def test_weld_area_blocked_when_dispersoids_exceed_the_matching_area():
    # 0.75 * 0.16 = 0.12 < 0.2: the printed area would be negative
    result = weld_area(np.array([2.0, 2.0]), 0.4, 0.4, np.array([0.2, 0.0]))
    np.testing.assert_allclose(result.value, [0.0, 0.48 * np.pi])
    np.testing.assert_array_equal(result.clamped, [True, False])


def test_weld_force_and_strength():
    assert weld_force(2.0, 3.0) == pytest.approx(6.0)
    np.testing.assert_array_equal(weld_strength(np.array([220e6, 90e6]), 150e6), [150e6, 90e6])


def test_elastic_recovery_force_by_hand():
    # r_p = R_p = H = 1 and delta = sqrt(6)/pi^2 make pi^4 delta^2 H^2 / 6 = 1:
    # head-on, pi (0.5 + 1) = 1.5 pi
    delta = np.sqrt(6.0) / np.pi**2
    assert elastic_recovery_force(1.0, 1.0, 1.0, delta, 0.5) == pytest.approx(1.5 * np.pi)
    # tan = 1: the elastic term is divided by sqrt(7/3) = 1.527525 -> pi (0.5 + 0.654654)
    assert elastic_recovery_force(1.0, 1.0, 1.0, delta, 0.5, 1.0) == pytest.approx(np.pi * 1.154654)


def test_elastic_recovery_force_with_the_printed_constant():
    # Eq. 7 as printed, (1 + 1.33 tan^2)^0.5, for the elastic term alone
    r_p, hardness, radius, delta, tan_theta = 50e-6, 1e9, 40e-6, 2.25e-12, 0.8
    printed = (
        np.pi
        * r_p**2
        * hardness
        * np.pi**4
        / (6 * np.sqrt(1 + 1.33 * tan_theta**2))
        * (radius / r_p) ** 2
        * delta**2
        * hardness**2
    )
    assert elastic_recovery_force(r_p, hardness, radius, delta, 0.0, tan_theta) == pytest.approx(
        printed, rel=2e-3
    )


def test_elastic_recovery_force_grows_as_h_cubed():
    # docs/sources.md 1.4: the elastic recovery grows as H^3 (no dispersoids)
    delta = 2.25e-12
    ratio = elastic_recovery_force(1e-4, 2e9, 1e-4, delta) / elastic_recovery_force(
        1e-4, 1e9, 1e-4, delta
    )
    assert ratio == pytest.approx(8.0)


def test_shear_force_by_hand():
    # pi sqrt((4/9) / (7/3)) = pi sqrt(0.190476) = pi * 0.436436 = 1.371103; head-on 0
    assert shear_force(1.0, 1.0, 1.0) == pytest.approx(1.371103, rel=1e-6)
    assert shear_force(1.0, 1.0, 0.0) == 0.0
    # printed: sqrt(0.44 / 2.33) = 0.434561
    assert shear_force(1.0, 1.0, 1.0) / np.pi == pytest.approx(0.434561, rel=1e-2)


@pytest.mark.parametrize("tan_theta", [0.2, 1.0, 3.0])
def test_shear_force_over_plastic_force_is_sigma_t_over_sigma_e(tan_theta):
    # Eq. 8 from Appendix A: T_b / (pi r_p^2 H) = sigma_t / sigma_e (A5, A6) at sigma_e = H
    sigma_n = normal_stress(0.0, 1.0, 1.0)
    sigma_t = tangential_stress(0.0, 1.0, 1.0, tan_theta)
    ratio = sigma_t / effective_stress(sigma_n, sigma_t)
    assert shear_force(1.0, 1.0, tan_theta) / np.pi == pytest.approx(ratio, rel=1e-12)


def test_weld_holds_by_hand():
    # 25 >= 9 + 3 * 4 = 21 holds; 25 >= 9 + 3 * 6.25 = 27.75 does not
    np.testing.assert_array_equal(weld_holds(5.0, 3.0, np.array([2.0, 2.5])), [True, False])
    assert weld_holds(5.0, 5.0, 0.0)  # equality holds


def test_a_bared_fraction_at_rounding_level_is_none():
    # a surface recomputed unchanged bares 0 or a rounding error (1.1e-16 of it)
    np.testing.assert_array_equal(
        beyond_rounding(np.array([0.0, 1.1e-16, 1e-12, 2e-12, 0.3])),
        [0.0, 0.0, 0.0, 2e-12, 0.3],
    )
