"""The outputs and floors of milled powder (docs/model.md 6), on small scenes, against
identities worked out by hand: flake axes and volume, the hall_petch law and the
crystallite size on each particle's strain, overflow size bins, the particle-size floor, and the
process control agent at its limits."""

import numpy as np
import pytest
from support import scenes
from support.scenes import species

from model.engine import Engine, run_scene

# three particles caught at every step (each impact draws its own position): the volume-
# weighted median of any quantity monotone in the strain is the middle particle's
EVERY_STEP = {"catch_probability": 1.0}


def test_flake_axes_hold_the_volume_of_the_volume_equivalent_sphere():
    # deformation only: (2c)^2 (2b) = d^3 for an oblate spheroid
    ds = run_scene(
        scenes.scene(time="2 min", effects=["deformation"], particles=3, numerics=EVERY_STEP)
    )
    width, thickness, d50 = ds.flake_diameter_d50, ds.flake_thickness_d50, ds.d50
    np.testing.assert_allclose(width**2 * thickness, d50**3, rtol=1e-12)
    assert float(width[0]) == float(thickness[0]) == pytest.approx(50e-6)  # the feed's spheres
    assert width[-1] > d50[-1] > thickness[-1]  # flattened


def test_hall_petch_hardness_and_crystallites_follow_each_particles_strain():
    # Cu presets: H0 0.49 GPa, H_cw 1.1 GPa, eps_rho 1, k_H 85.8 kPa m^1/2, d0 10 um,
    # d_ss 27.5 nm, eps_d 8: hardness and crystallite size by hand from each particle's
    # accumulated strain, the dataset's values their volume-weighted means
    engine = Engine(scenes.scene(time="30 min", effects=["deformation", "hardening"], particles=16))
    ds = engine.run()
    strain = engine.pop["species_strain"][:, 0]
    d0, dss = 10e-6, 27.5e-9
    size = 1 / (1 / dss - (1 / dss - 1 / d0) * np.exp(-strain / 8.0))
    hardness = 1.1e9 - (1.1e9 - 0.49e9) * np.exp(-strain) + 85.8e3 * (size**-0.5 - d0**-0.5)
    np.testing.assert_allclose(engine.pop["hardness"], hardness, rtol=1e-12)
    # deformation keeps volumes: every particle weighs alike in the means
    assert float(ds.crystallite_size[-1]) == pytest.approx(size.mean(), rel=1e-12)
    assert float(ds.hardness_mean[-1]) == pytest.approx(hardness.mean(), rel=1e-12)
    assert float(ds.crystallite_size[0]) == d0 and np.all(np.diff(ds.crystallite_size) <= 0)


def test_particles_outside_the_size_bins_are_counted_not_clipped():
    # 16 mm particles (above the 10 mm top bin) against 4.8 mm balls: every particle is
    # in the upper overflow fraction, and larger than the ball
    ds = run_scene(scenes.scene(species("Cu", "8 mm"), time="1 min", effects=["deformation"]))
    np.testing.assert_array_equal(ds.size_fraction_above_bins, 1.0)
    np.testing.assert_array_equal(ds.size_distribution.sum("size_bin"), 0.0)
    np.testing.assert_array_equal(ds.size_fraction_below_bins, 0.0)
    assert ds.validity_particle_larger_than_ball.values[-1] > 0
    assert ds.validity_particle_larger_than_ball.attrs["validity_kind"] == "domain"


def test_no_fragment_below_a_few_steady_crystallites():
    # every caught particle fractures (as in tests/engine/hard_cases/test_population.py)
    # from 0.4 um: fragments stop at 5 x 27.5 nm = 137.5 nm across, which the floor refuses
    floor = 5 * 27.5e-9
    ds = run_scene(
        scenes.scene(
            species(
                "Cu",
                "0.2 um",
                hardness_law="constant",
                fracture_strain=1e-9,
                fracture_toughness="1e-3 MPa*m**0.5",
            ),
            time="2 min",
            effects=["deformation", "hardening", "fracture"],
            numerics=EVERY_STEP,
            physics={"fragment_split": "halves"},
        )
    )
    assert ds.validity_particle_size_floor.values[-1] > 0
    assert float(ds.d10.min()) >= floor
    assert float(ds.d50[-1]) < 0.4e-6 / 2 ** (1 / 3)  # it did fracture before the floor


def _thin_flakes(min_crystallites, kernel):
    """Cu flakes of 25 um whose 2b starts at half of 5 steady crystallites (5 x 27.5 nm),
    flattened further (no welds or fractures: the shapes only fall)."""
    thickness = 0.5 * 5 * 27.5e-9
    return scenes.scene(
        species("Cu", "25 um", shape_factor=(thickness / 50e-6) ** 1.5),
        time="2 min",
        effects=["deformation", "hardening"],
        physics={"min_crystallites": min_crystallites},
        numerics={"kernel": kernel},
    )


@pytest.mark.parametrize("kernel", ["numpy", "compiled"])
def test_flakes_thinner_than_a_few_crystallites_are_counted(kernel):
    # every impact leaves a flake thinner than 5 crystallites: every one is counted
    engine = Engine(_thin_flakes(5.0, kernel))
    engine.run()
    assert engine.kernel == kernel and engine.particle_impacts > 0
    assert engine.counters["validity_flake_below_crystallites"] == engine.particle_impacts
    # with no crystallites across, nothing is counted
    assert Engine(_thin_flakes(0.0, kernel)).run().validity_flake_below_crystallites[-1] == 0
    # nor below a thickness no flake reaches: at the shape-factor floor 1e-6 a 25 um particle
    # is 2b = 50 um x 1e-4 = 5 nm thick, more than 0.1 x 27.5 nm = 2.75 nm
    engine = Engine(_thin_flakes(0.1, kernel))
    engine.run()
    assert engine.counters["validity_shape_factor_floor"] > 0
    assert engine.counters["validity_flake_below_crystallites"] == 0


def _agent_scene(amount, **agent):
    return scenes.scene(
        species("Al", "25 um"),
        time="1 h",
        interval="10 min",
        effects=["deformation", "hardening", "welding", "fracture", "pca"],
        pca={"agent": "stearic-acid", "amount": amount, **agent},
    )


def test_an_agent_of_no_amount_changes_nothing():
    without = run_scene(
        scenes.scene(
            species("Al", "25 um"),
            time="1 h",
            interval="10 min",
            effects=["deformation", "hardening", "welding", "fracture"],
        )
    )
    none = run_scene(_agent_scene("0 wt%"))
    for name in ("d50", "hardness_mean", "shape_factor_mean", "weld_rate"):
        np.testing.assert_array_equal(none[name], without[name])
    np.testing.assert_array_equal(none.pca_coverage, 0.0)


def test_a_full_film_of_a_perfect_agent_stops_every_weld_and_only_new_surface_consumes_it():
    # 1 wt% stearic acid: a monolayer of 4.3 m2 per gram of powder, far above the feed's
    # 0.044 m2/g (3 / (rho R)); efficiency 1 hides all bared metal while the film covers all
    kept = run_scene(_agent_scene("1 wt%", consumption=0.0))
    # the output intervals in which no impact saw the film spread thin (the counter, summed
    # to each output time); the coverage at an output time is no proxy: welds shrink the
    # powder's surface, so the film can cover it all again after a spell of welds
    thin = kept.validity_pca_spread_thin.values
    covered = np.diff(thin, prepend=0) == 0
    assert covered[:2].all() and not covered.all()
    np.testing.assert_array_equal(kept.weld_rate.values[covered], 0.0)
    assert kept.weld_rate.values[~covered].sum() > 0.0  # spread thin, the powder welds
    np.testing.assert_array_equal(kept.pca_remaining, 1.0)  # nothing consumes it
    consumed = run_scene(_agent_scene("1 wt%", consumption=0.05))
    assert np.all(np.diff(consumed.pca_remaining.values) <= 0)
    assert consumed.pca_remaining.values[-1] < 1.0
