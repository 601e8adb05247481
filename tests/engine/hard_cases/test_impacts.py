"""Hard impacts: approaches past the coating, the slowest and fastest balls, grazing angles."""

import numpy as np
import pytest
from support import scenes
from support.invariants import APPROACH, DYNAMIC, SHAPE_FLOOR, run_case
from support.scenes import CU, species

from model.config.errors import ParameterError

# Al is the softest preset (0.25 GPa): Eq. 1's approach grows as H^-1/2.
SOFT_AL = species("Al", "10 um")
# Eq. 1 at the centre: alpha0 = R v (rho_b / H)^1/2 = 2.4 mm x 10 m/s x (7860 / 0.25e9)^1/2
# = 135 um, seven times a 20 um coating.
FAST_THIN_MILL = {"impact_velocity": "10 m/s", "coating_thickness": "20 um"}


def test_approach_exceeding_the_coating_thickness():
    # Soft Al, 10 m/s balls, a 20 um coating: Eq. 4 diverges and the strain is capped at 3.
    # Half an impact per particle on average, so no particle flattens to the floor
    # (f_s e^-4.5 per capped impact), and at H = 0.25 GPa the capped strain's rate,
    # 3 / tau = 6e4 1/s, stays below the dynamic limit of 1e5 1/s.
    scene = scenes.scene(
        SOFT_AL, effects=["deformation"], time="20 s", interval="5 s", mill=FAST_THIN_MILL
    )
    engine, ds = run_case(scene, domain={APPROACH})
    assert np.min(engine.pop["shape"]) < np.exp(-4.5) * (1 + 1e-9)  # capped strains took place


def test_approach_exceeding_the_coating_with_welding_and_fracture():
    # As above with the default effects: capped strains of 3 exceed Cu-like eps_c = 0.2,
    # so most impacted particles fracture (and the fragments re-form the shape).
    scene = scenes.scene(SOFT_AL, time="20 s", interval="5 s", mill=FAST_THIN_MILL)
    _, ds = run_case(scene, domain={APPROACH})
    assert ds.fracture_probability.values[1:].max() > 0.5


def test_the_largest_strain_cap_keeps_eq_4_finite():
    # physics.max_impact_strain is limited to 30: above about 36.7 the approach limit
    # 1 - e^-cap rounds to 1.0 and a capped approach would give Eq. 4's -ln(1 - 1).
    # At the largest admissible cap every capped impact must still be finite.
    scene = scenes.scene(
        SOFT_AL,
        effects=["deformation"],
        time="20 s",
        interval="5 s",
        mill=FAST_THIN_MILL,
        physics={"max_impact_strain": 30.0},
    )
    # A capped strain of ~30 in tau = 5e-5 s is far past the dynamic limit, and one such
    # impact flattens to the floor (e^-45 < 1e-6).
    run_case(scene, domain={APPROACH, DYNAMIC, SHAPE_FLOOR})
    with pytest.raises(ParameterError, match="must be at most 30"):
        scenes.scene(SOFT_AL, time="5 s", physics={"max_impact_strain": 40.0})


def test_impact_velocity_of_a_hundredth_of_a_metre_per_second():
    # 0.01 m/s: alpha0 = 0.24 um, so a particle is caught once per ~3200 s and barely
    # strains.  Ten hours give about ten impacts per particle; inside the domain.
    scene = scenes.scene(CU, time="10 h", interval="1 h", mill={"impact_velocity": "0.01 m/s"})
    _, ds = run_case(scene)
    assert ds.impact_interval.values[0] > 3000.0
    assert 5 < ds.impacts_per_particle.values[-1] < 20
    assert ds.shape_factor_mean.values[-1] > 0.98  # hardly flattened


def test_impact_velocity_of_twenty_metres_per_second():
    # 20 m/s: alpha0 = 190 um, twice the 100 um coating, so strains are capped at 3, their
    # rate 3 / tau passes 1e5 1/s once the Cu hardens (tau falls as H^-1/2), and
    # repeated capped flattening reaches the shape-factor floor.  ForgingFracture dominates.
    scene = scenes.scene(CU, time="1 min", interval="10 s", mill={"impact_velocity": "20 m/s"})
    _, ds = run_case(scene, domain={APPROACH, DYNAMIC, SHAPE_FLOOR})
    assert ds.fracture_probability.values[1:].mean() > 0.5


def grazing(angle: str, impacts: float):
    """Cu in the Table A1 mill, every collision at `angle`, milled for `impacts` initial
    impact intervals (the zone, and so the catch rate, shrinks with Eq. A20's factor)."""
    spec = {
        "effects": ["deformation", "hardening", "welding", "fracture", "impact_angle"],
        "mill": {
            **scenes.TABLE_A1_MILL,
            "impact_angle_distribution": "fixed",
            "impact_angle": angle,
        },
        "powder": [CU],
        "numerics": {"particles": 64},
    }
    return scenes.milled_scene(spec, impacts, 10)


def test_impact_angle_near_ninety_degrees():
    # Every collision at 89.9 deg: Eq. A20's approach factor cos(theta) (1 + 3C^2 tan^2)^1/4,
    # with tan slip-limited to mu / C = 0.75, is sin(0.1 deg) 1.75^(1/4) = 2.0e-3, so
    # particles barely deform; the slip-limited tangential force (Eq. 8) defeats every weld.
    # The zone shrinks by the same factor, and so does the catch rate: 60 impacts take 68 h.
    # Inside the domain.
    scene = grazing("89.9 deg", 60)
    assert scene.milling_time > 60 * 3600
    _, ds = run_case(scene)
    assert ds.impacts_per_particle.values[-1] > 50
    assert ds.shape_factor_mean.values[-1] > 0.9
    assert np.all(ds.weld_rate.values == 0)


def test_impact_angle_of_exactly_ninety_degrees():
    # "90 deg" is the top of mill.impact_angle's range [0, pi/2]: a grazing collision with
    # cos(theta) = 6e-17 in floating point and tan(theta) = 1.6e16, slip-limited to mu / C.
    # The approach (Eq. A20) is ~1e-16 of the head-on one: strains of ~1e-17, nothing welds.
    # So is the zone, and so the catch rate: ten impacts take 4e10 years.
    scene = grazing("90 deg", 10)
    _, ds = run_case(scene)
    assert ds.impacts_per_particle.values[-1] > 9
    assert ds.shape_factor_mean.values[-1] > 1 - 1e-12
    assert np.all(ds.weld_rate.values == 0)
