"""model/physics/mills/angles.py: the zone factor of the mill's collisions and the angles of
the caught ones, against the law worked out by hand (tests/support/oblique.py)."""

import math
import types

import numpy as np
import pytest
from support import oblique

from model.physics.mills import angles

DEG = math.pi / 180.0


def mill(distribution="isotropic", angle=0.0, friction=0.5):
    return types.SimpleNamespace(
        impact_angle_distribution=distribution, impact_angle=angle, friction_coefficient=friction
    )


def test_a_fixed_angle_traps_its_own_zone_by_hand():
    assert angles.mean_zone_factor(mill("fixed", 0.0)) == 1.0
    # 10 deg: C tan = 0.11755 < mu = 0.5, no slip; 1 + (4/3) tan^2 = 1.0414549;
    # cos 10 deg 1.0414549^(1/4) = 0.98480775 * 1.0102069 = 0.9948591
    assert angles.mean_zone_factor(mill("fixed", 10 * DEG)) == pytest.approx(0.9948591, rel=1e-7)
    # 40 deg (the planetary preset's): C tan = 0.5594 > 0.5, slipping at tan = mu/C = 0.75;
    # 1 + 3 mu^2 = 1.75, cos 40 deg 1.75^(1/4) = 0.76604444 * 1.1501633 = 0.8810762
    assert angles.mean_zone_factor(mill("fixed", 40 * DEG)) == pytest.approx(0.8810762, rel=1e-7)


def test_isotropic_mean_zone_without_friction_is_two_thirds():
    # mu = 0: no tangent at all, f = cos theta = (1 - x)^(1/2), whose mean over x is 2/3
    assert angles.mean_zone_factor(mill(friction=0.0)) == pytest.approx(2.0 / 3.0, abs=1e-9)


@pytest.mark.parametrize("friction", [0.1, 0.5, 1.0, 3.0, math.inf])
def test_isotropic_mean_zone_matches_the_closed_form(friction):
    expected = oblique.mean_factor(friction)
    assert angles.mean_zone_factor(mill(friction=friction)) == pytest.approx(expected, abs=3e-9)


def test_the_mean_zone_at_the_default_friction_by_hand():
    # mu = 0.5: slip from x_s = 0.5625 / 1.5625 = 0.36; the slipping part is
    # (2/3) 1.75^(1/4) 0.64^(3/2) = 0.392589, the series part 0.346947: <f> = 0.739536,
    # so the head-on catch rate overcounts 1 / 0.739536 = 1.352 times
    assert oblique.slip_onset(0.5) == pytest.approx(0.36, rel=1e-12)
    assert oblique.mean_factor(0.5) == pytest.approx(0.739536, abs=1e-6)
    assert angles.mean_zone_factor(mill()) == pytest.approx(0.739536, abs=1e-6)


@pytest.mark.parametrize("friction", [0.0, 0.5, math.inf])
def test_the_table_is_the_zone_weighted_inverse_cdf(friction):
    table = angles.caught_angle_table(mill(friction=friction))
    probabilities = np.arange(len(table)) / (len(table) - 1)
    assert table[0] == 0.0 and table[-1] == 1.0 and np.all(np.diff(table) > 0)
    assert np.max(np.abs(oblique.caught_cdf(table, friction) - probabilities)) < 5e-9
    # between the entries, the interpolation's error (docstring of angles._isotropic)
    u = (np.arange(16 * 1024) + 0.5) / (16 * 1024)
    error = np.abs(oblique.caught_cdf(np.sin(angles.caught_angles(table, u)) ** 2, friction) - u)
    assert np.max(error[u < 0.9]) < 4e-7
    assert np.max(error[u < 0.999]) < 3e-5
    assert np.max(error) < 1.5e-4


def test_caught_angles_lean_towards_head_on():
    # Equal draws give a smaller angle than the unweighted law's arcsin(u^(1/2)).
    table = angles.caught_angle_table(mill())
    u = np.linspace(0.01, 0.99, 99)
    assert np.all(angles.caught_angles(table, u) < np.arcsin(np.sqrt(u)))
    # and near head-on, where f = 1, the caught density is 1/<f> times the unweighted one
    # (to the first interval's linear interpolation of x(u))
    assert angles.caught_angles(table, 1e-6) == pytest.approx(
        math.asin(math.sqrt(1e-6 * oblique.mean_factor(0.5))), rel=1e-4
    )


def test_fixed_angles_need_no_table():
    assert angles.caught_angle_table(mill("fixed", 40 * DEG)) is None


def test_the_table_is_computed_once_and_read_only():
    table = angles.caught_angle_table(mill(friction=0.7))
    assert angles.caught_angle_table(mill(friction=0.7)) is table and not table.flags.writeable
