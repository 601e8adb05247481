"""Eqs. 2-3 and the hardness-law registry (model.physics.hardening) against hand-worked values."""

import inspect

import numpy as np
import pytest

from model.physics.hardening import (
    HARDNESS_LAWS,
    capped_hardness,
    constant_hardness,
    flow_stress,
    hall_petch_hardness,
    ludwik_hardness,
    refined_crystallite_size,
    voce_hardness,
)

MEDIA = 7.5e9
CU = {
    "hardness": 0.49e9,
    "strength_coefficient": 530e6,
    "hardening_exponent": 0.44,
    "saturation_hardness": 1.6e9,
    "voce_strain": 1.0,
}


def test_flow_stress_by_hand():
    # 100 + 200 * 4^0.5 = 500
    assert flow_stress(100.0, 200.0, 4.0, 0.5) == pytest.approx(500.0)


def test_ludwik_hardness_by_hand():
    # 1e9 + 3 * 1e8 * 4^0.5 = 1.6e9; at zero strain H0
    assert ludwik_hardness(4.0, 1e9, 1e8, 0.5) == pytest.approx(1.6e9)
    assert ludwik_hardness(0.0, 1e9, 1e8, 0.5) == 1e9


def test_eq_3_is_three_times_eq_2():
    # H_v = 3 sigma_y with H_v0 = 3 sigma_y0
    strain = np.array([0.0, 0.1, 1.0, 10.0])
    np.testing.assert_allclose(
        ludwik_hardness(strain, 3 * 70e6, 530e6, 0.44),
        3 * flow_stress(70e6, 530e6, strain, 0.44),
        rtol=1e-14,
    )


def test_voce_hardness_by_hand():
    # H0 = 1, Hs = 2, eps_c = 1: 1 at eps = 0; 2 - 1/e = 1.6321206 at eps = 1
    values = voce_hardness(np.array([0.0, 1.0]), 1.0, 2.0, 1.0)
    np.testing.assert_allclose(values, [1.0, 1.6321206], rtol=1e-7)


@pytest.mark.parametrize("strain", [700.0, 1e4, 1e12])
def test_voce_hardness_saturates_without_underflow(strain):
    # accumulated strains of long runs; exp(-eps) alone would underflow (errors raise here)
    assert voce_hardness(strain, 1e9, 2e9, 1.0) == 2e9


def test_constant_hardness_keeps_the_strain_shape_and_is_writable():
    values = constant_hardness(np.zeros((2, 3)), 4e9)
    assert values.shape == (2, 3)
    np.testing.assert_array_equal(values, 4e9)
    values[0, 0] = 0.0  # a fresh array, not a read-only broadcast view


def test_constant_hardness_broadcasts_over_hardness():
    np.testing.assert_array_equal(constant_hardness(0.5, np.array([1.0, 2.0])), [1.0, 2.0])


def test_registry_names_and_parameters_match_the_functions():
    assert set(HARDNESS_LAWS) == {"ludwik", "voce", "constant", "hall_petch"}
    for law in HARDNESS_LAWS.values():
        names = list(inspect.signature(law.function).parameters)
        assert names[0] == "strain" and tuple(names[1:]) == law.parameters


def test_capped_hardness_below_the_media_is_the_law():
    # Cu Ludwik at eps = 1: 0.49e9 + 3 * 530e6 = 2.08e9 < 7.5e9
    result = capped_hardness("ludwik", 1.0, MEDIA, **CU)
    assert result.value == pytest.approx(2.08e9) and not result.clamped


def test_capped_hardness_cap_at_media_is_reported():
    # Cu Ludwik at eps = 100: 0.49e9 + 1.59e9 * 100^0.44 = 0.49e9 + 1.59e9 * 7.5858 = 12.55e9
    result = capped_hardness("ludwik", np.array([1.0, 100.0]), MEDIA, **CU)
    np.testing.assert_allclose(result.value, [2.08e9, MEDIA], rtol=1e-12)
    np.testing.assert_array_equal(result.clamped, [False, True])


def test_capped_hardness_voce_and_constant_pick_their_parameters():
    # extra fields in `parameters` are ignored; Voce at eps = 1: 1.6e9 - 1.11e9/e = 1.19166e9
    assert capped_hardness("voce", 1.0, MEDIA, **CU).value == pytest.approx(1.19166e9, rel=1e-5)
    assert capped_hardness("constant", 5.0, MEDIA, **CU).value == pytest.approx(0.49e9)


def test_capped_hardness_of_powder_harder_than_the_media():
    result = capped_hardness("constant", 0.0, 6e9, hardness=8e9)
    assert result.value == 6e9 and result.clamped


def test_capped_hardness_unknown_law():
    with pytest.raises(KeyError):
        capped_hardness("hollomon", 1.0, MEDIA, **CU)


# --- crystallite refinement and Hall-Petch (docs/model.md 6.3-6.4) ----------------------------

D0, DSS, EPS_D = 10e-6, 27.5e-9, 8.0
CU_HP = {
    "hardness": 0.49e9,
    "cold_worked_hardness": 1.1e9,
    "cold_work_strain": 1.0,
    "hall_petch_coefficient": 85.8e3,
    "crystallite_size": D0,
    "steady_crystallite_size": DSS,
    "refinement_strain": EPS_D,
}


def test_crystallites_start_at_d0_and_end_at_the_steady_size():
    sizes = refined_crystallite_size(np.array([0.0, 1e4]), D0, DSS, EPS_D)
    np.testing.assert_allclose(sizes, [D0, DSS], rtol=1e-12)


def test_boundary_density_relaxes_exponentially_by_hand():
    # at eps = eps_d: 1/d = 1/27.5e-9 - (1/27.5e-9 - 1/10e-6) / e
    #               = 3.63636e7 - (3.63636e7 - 1e5) x 0.367879 = 2.30229e7 -> d = 43.435 nm
    assert refined_crystallite_size(EPS_D, D0, DSS, EPS_D) == pytest.approx(43.435e-9, rel=1e-4)


def test_refinement_is_monotone_in_strain():
    sizes = refined_crystallite_size(np.linspace(0, 100, 201), D0, DSS, EPS_D)
    assert np.all(np.diff(sizes) < 0)


def test_hall_petch_predicts_the_copper_plateau():
    # H_ss = 1.1 GPa + 85.8e3 (1/sqrt(27.5e-9) - 1/sqrt(10e-6)) = 1.1e9 + 85.8e3 x 5714.0
    #      = 1.59026 GPa: the 1.59 GPa plateau of milled Cu the coefficient was chosen for
    assert hall_petch_hardness(1e4, **CU_HP) == pytest.approx(1.59026e9, rel=1e-4)


def test_hall_petch_starts_at_the_annealed_hardness_and_rises():
    values = hall_petch_hardness(np.array([0.0, 0.5, 5.0, 50.0]), **CU_HP)
    assert values[0] == pytest.approx(0.49e9)
    assert np.all(np.diff(values) > 0)


def test_hall_petch_without_refinement_is_the_dislocation_voce():
    # d0 = d_ss: no Hall-Petch term; H_cw - (H_cw - H0) e^-1 at eps = eps_rho
    flat = {**CU_HP, "steady_crystallite_size": D0}
    expected = 1.1e9 - (1.1e9 - 0.49e9) * np.exp(-1.0)
    assert hall_petch_hardness(1.0, **flat) == pytest.approx(expected, rel=1e-12)
