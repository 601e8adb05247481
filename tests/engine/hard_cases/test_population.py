"""Hard populations: very many impacts, tiny particle counts, three species, all-fracture."""

import numpy as np
import pytest
from support import scenes
from support.invariants import COMMINUTION, SHAPE_FLOOR, run_case
from support.scenes import CU, species

#: Cu's plateaus by hand (model/config/presets/materials.toml): voce's saturation
#: hardness; hall_petch's H_cw + k_H (d_ss^-1/2 - d0^-1/2), 1.1 GPa plus 85.8 kPa m^1/2 on
#: crystallites refined from 10 um to 27.5 nm.
CU_PLATEAU = {"voce": 1.6e9, "hall_petch": 1.1e9 + 85.8e3 * (27.5e-9**-0.5 - 10e-6**-0.5)}


@pytest.mark.parametrize("law", CU_PLATEAU)
def test_a_hundred_thousand_impacts_per_particle(law):
    # 2e7 collisions per second (5000 times the SPEX preset) catch every particle every
    # 3 ms; 5 min of milling is 1e5 time steps of one impact each.  Without welds or
    # fractures (the cheap path, 32 particles) accumulated strains reach ~1e4: the laws'
    # exponentials must not underflow, and flattening with nothing to re-form the
    # particles holds them at the shape-factor floor, the one domain exit expected.
    scene = scenes.scene(
        species("Cu", "25 um", hardness_law=law),
        effects=["deformation", "hardening"],
        time="5 min",
        interval="1 min",
        particles=32,
        mill={"collision_frequency": "2e7 1/s"},
        numerics={"catch_probability": 1.0},  # one impact per particle per step
    )
    engine, ds = run_case(scene, domain={SHAPE_FLOOR})
    assert ds.impacts_per_particle.values[-1] > 1e5
    assert np.all(engine.pop["hardness"] == pytest.approx(CU_PLATEAU[law], rel=1e-12))


@pytest.mark.parametrize("particles", [2, 3])
def test_a_single_species_with_a_tiny_number_of_simulation_particles(particles):
    # N = 2 or 3: one pair (or a pair and a single) per step; a weld leaves one particle,
    # which the population doubles back (N/2 = 1); quantiles of one or two values.
    scene = scenes.scene(CU, time="10 min", interval="1 min", particles=particles)
    _, ds = run_case(scene)
    assert ds.impacts_per_particle.values[-1] > 40
    assert ds.weld_rate.values.sum() > 0


def test_milling_time_shorter_than_one_impact_interval():
    # 1 s of milling against ~8 s between impacts: one step with catch probability ~0.12,
    # so most particles are never impacted.  Inside the domain.
    scene = scenes.scene(CU, time="1 s", particles=256)
    _, ds = run_case(scene)
    assert ds.impact_interval.values[0] > 1.0
    assert 0 < ds.impacts_per_particle.values[-1] < 1
    assert len(ds.time) == 101  # the default interval, milling_time / 100


def test_three_species_at_once():
    # Cu, Nb and Y2O3 with every effect that applies in argon: compositions of three
    # columns mixed by A-A welds and A-B-A encapsulation, per-species hardness laws
    # (voce, voce, constant) and one brittle dispersoid species.  Inside the domain.
    scene = scenes.scene(
        species("Cu", "25 um", 0.5),
        species("Nb", "20 um", 0.4),
        species("Y2O3", "5 um", 0.1),
        effects=[
            "deformation",
            "hardening",
            "welding",
            "encapsulation",
            "fracture",
            "dispersoids",
            "lamellae",
        ],
        time="10 min",
        interval="1 min",
        particles=128,
    )
    _, ds = run_case(scene)
    assert ds.species_hardness_mean.shape == (len(ds.time), 3)
    assert ds.composite_fraction.values[-1] > 0  # the species did mix
    assert ds.encapsulation_rate.values.sum() > 0


def test_every_particle_fractures_at_every_impact():
    # Made so: fracture strain 1e-9, so any thinning reaches eps_c = 2 eps_f (Eq. 12), and
    # K_Ic = 1e-3 MPa m^1/2, so a_c (~J_Ic = K^2/E) is nanometres and q << 1 in Eq. 16; a
    # constant hardness law keeps every particle as hard as the coating, so every caught
    # particle strains (alpha = (1 - U) alpha0 > 0).  No particle is below the limit.
    def fractured(split):
        scene = scenes.scene(
            species(
                "Cu",
                "25 um",
                hardness_law="constant",
                fracture_strain=1e-9,
                fracture_toughness="1e-3 MPa*m**0.5",
            ),
            effects=["deformation", "hardening", "fracture"],
            time="1 min",
            interval="10 s",
            physics={"fragment_split": split},
            # every particle impacted every step: the same number of impacts for all of them
            numerics={"catch_probability": 1.0},
        )
        ds = run_case(scene, quiet={COMMINUTION})[1]
        assert np.all(ds.fracture_probability.values[1:] == 1.0)
        return ds

    halves, beta = fractured("halves"), fractured("beta")
    # each impact halves the volume: d50 falls by 2^(1/3) per impact per particle
    impacts = halves.impacts_per_particle.values[-1]
    d50 = halves.d50.values
    assert d50[-1] == pytest.approx(d50[0] * 2 ** (-impacts / 3), rel=0.1)
    # unequal fragments (drawn from their own stream) make as many particles as halves
    np.testing.assert_allclose(beta.particles_per_kg, halves.particles_per_kg, rtol=1e-12)
    assert not np.array_equal(beta.d50.values, d50)
