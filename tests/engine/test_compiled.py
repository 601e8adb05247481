"""The compiled kernel (model/engine/compiled/kernel.c) against the numpy engine it mirrors.

Both kernels draw the same random numbers in the same order, so for every supported
scene they must take the same steps, make the same weld and fracture decisions and end
with the same population, equal to rounding (the C maths is libmvec's, not numpy's).
"""

import concurrent.futures
import warnings

import numpy as np
import pytest
import xarray as xr
from support import scenes
from support.scenes import species

from model.config.errors import ParameterError
from model.config.parameters import PHYSICS_DEFAULTS
from model.effects import EFFECTS
from model.engine import Engine
from model.engine import engine as engine_module
from model.engine.compiled import build, gate, stepper
from model.engine.compiled.stepper import failure
from model.engine.engine import choose_kernel

#: Every effect kernel.c implements (the gate's table); the scenes below use them all.
KERNEL_EFFECTS = tuple(name for name, on in gate.EFFECTS.items() if on)
RTOL = 1e-9  # rounding differences carried through a few hundred steps stay far below this
ATOL_FRACTION = 1e-12  # for fractions in [0, 1], where 0 may come out as one rounding error


def scene(
    effects=KERNEL_EFFECTS,
    material="Cu",
    law="voce",
    time="30 min",
    particles=256,
    mill=None,
    base_mill=scenes.TABLE_A1_MILL,
    **physics,
):
    """One species of 25 um in the SPEX mill (Table A1 unless `base_mill` is {}), records
    every 5 min, seed 3."""
    return scenes.scene(
        species(material, "25 um", hardness_law=law),
        time=time,
        interval="5 min",
        effects=effects,
        particles=particles,
        seed=3,
        mill=mill or {"preset": "spex-8000"},
        base_mill=base_mill,
        physics={**scenes.COMPILED_READINGS, **physics},
    )


def run(s, kernel):
    engine = Engine(s.with_numerics(kernel=kernel))
    return engine, engine.run()


def assert_same_run(s):
    (a, ds_a), (b, ds_b) = run(s, "numpy"), run(s, "compiled")
    assert (a.kernel, b.kernel) == ("numpy", "compiled")
    assert ds_b.attrs["kernel"] == "compiled"
    # The same steps, particles caught, events and counters: exactly.
    assert (b.steps, b.particle_impacts) == (a.steps, a.particle_impacts)
    assert (b.pop.n, b.pop.weight, b.pop.merged_away) == (a.pop.n, a.pop.weight, a.pop.merged_away)
    assert b.counters == a.counters
    assert sorted(b.pop.names) == sorted(a.pop.names)
    for name in a.pop.names:
        atol = ATOL_FRACTION if name == "exposed_fraction" else 0.0
        np.testing.assert_allclose(b.pop[name], a.pop[name], rtol=RTOL, atol=atol, err_msg=name)
    assert set(ds_b.data_vars) == set(ds_a.data_vars)
    for name, var in ds_a.data_vars.items():
        atol = ATOL_FRACTION if var.attrs["units"] == "1" else 0.0
        np.testing.assert_allclose(ds_b[name], var, rtol=RTOL, atol=atol, err_msg=name)
    return a, b


def test_the_library_builds_and_loads():
    assert stepper.library() is not None, stepper.failure()


def test_loading_it_keeps_subnormal_numbers():
    """-ffast-math at link time would set flush-to-zero for the whole process."""
    stepper.library()
    tiny = np.array([np.finfo(float).smallest_subnormal])
    assert (tiny * 2.0)[0] > 0.0
    assert np.finfo(float).tiny / 4.0 > 0.0


@pytest.mark.parametrize(
    "effects",
    [
        ("deformation",),
        ("deformation", "hardening"),
        ("deformation", "hardening", "welding"),
        ("deformation", "hardening", "fracture"),
        ("deformation", "welding", "fracture"),
    ],
    ids="+".join,
)
def test_every_supported_combination_of_effects_matches_numpy(effects):
    a, _ = assert_same_run(scene(effects))
    assert a.particle_impacts > 10_000


@pytest.mark.parametrize("law", [law for law, on in gate.HARDNESS_LAWS.items() if on])
def test_every_hardness_law_matches_numpy(law):
    assert_same_run(scene(law=law))


@pytest.mark.parametrize(
    "option, reading",
    [  # every reading the gate marks implemented, other than the defaults
        (option, reading)
        for option, readings in gate.READINGS.items()
        for reading, on in readings.items()
        if on and reading != {**PHYSICS_DEFAULTS, **scenes.COMPILED_READINGS}[option]
    ],
)
def test_every_alternative_reading_matches_numpy(option, reading):
    assert_same_run(scene(**{option: reading}))


def test_a_brittle_species_matches_numpy():
    a, _ = assert_same_run(scene(("deformation", "hardening", "welding", "fracture"), "Y2O3"))
    assert a.props["ductile"][0] == 0.0


def test_both_ways_of_rescaling_the_population_match_numpy():
    """Welding alone halves the count until every particle is split; fracture alone doubles
    it until neighbours merge (with an odd count, three at once)."""
    shrinking, _ = assert_same_run(scene(("deformation", "hardening", "welding"), time="1 h"))
    assert shrinking.pop.weight < Engine(scene()).pop.weight  # split: weight halved
    growing, _ = assert_same_run(scene(("deformation", "hardening", "fracture"), time="2 h"))
    assert growing.pop.weight > Engine(scene()).pop.weight  # merged: weight doubled


@pytest.mark.parametrize(
    ("mill", "base_mill"),
    [
        ({"preset": "spex-8000"}, {}),  # the shaker's impact speeds (a periodic orbit)
        ({"preset": "attritor", "impact_share": "0.0005"}, {}),  # the granular gas
        ({"preset": "spex-8000", "impact_velocity_distribution": "granular"}, None),
    ],
    ids=["shaker", "attritor", "granular-weld-zone"],
)
def test_a_spread_of_impact_speeds_matches_numpy(mill, base_mill):
    """Each collision draws its speed from the mill's distribution on both kernels, and the
    draws matter: the same scene at the mean speed throughout ends elsewhere."""
    base = scenes.TABLE_A1_MILL if base_mill is None else base_mill
    physics = {"weld_region": "plastic_zone"} if base_mill is None else {}
    s = scene(mill=mill, base_mill=base, **physics)
    assert s.mill.impact_velocity_distribution != "fixed"
    assert_same_run(s)
    _, spread = run(s, "compiled")
    fixed = scene(mill={**mill, "impact_velocity_distribution": "fixed"}, base_mill=base, **physics)
    _, at_the_mean = run(fixed, "compiled")
    assert not np.allclose(spread["hardness_mean"], at_the_mean["hardness_mean"], rtol=1e-6)


def test_the_generic_bit_generator_path_matches_the_inline_pcg64():
    """Any bit generator other than PCG64 goes through numpy's function pointers."""
    s = scene()
    engine = Engine(s.with_numerics(kernel="compiled"))
    engine.stepper.params.pcg64 = 0
    generic = engine.run()
    xr.testing.assert_identical(generic, run(s, "compiled")[1])


def test_same_scene_and_seed_give_identical_output_in_concurrent_threads():
    """The kernel keeps no global state and releases the GIL: threads cannot interfere."""
    s = scene().with_numerics(kernel="compiled")
    alone = Engine(s).run()
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        together = list(pool.map(lambda _: Engine(s).run(), range(4)))
    for ds in together:
        xr.testing.assert_identical(ds, alone)


@pytest.mark.parametrize("off", ["hardening", "welding", "fracture", "lamellae"])
def test_an_effect_that_is_off_has_no_state_for_the_kernel(off):
    """The kernel receives NULL for the arrays of an effect that is off: touching one would
    crash the process, so a finished run shows its code did not run."""
    effects = [e for e in KERNEL_EFFECTS if e != off and not (off == "welding" and e == "lamellae")]
    engine = Engine(scene(effects).with_numerics(kernel="compiled"))
    ds = engine.run()
    state = {
        "hardening": ["species_strain"],
        "welding": ["surface_area", "exposed_fraction"],
        "fracture": ["formation_strain"],
        "lamellae": ["layers"],
    }[off]
    for name in state:
        assert name not in engine.pop
    for field, name in stepper.POP_ARRAYS:
        assert (getattr(engine.stepper.pop, field) is None) == (name not in engine.pop)
    for name in EFFECTS[off].outputs:  # registry entries may carry a note after the name
        assert name.split()[0] not in ds


def test_auto_chooses_numpy_where_the_kernel_does_not_apply():
    two_species = scenes.scene(
        species("Cu", "25 um", 0.5),
        species("Nb", "25 um", 0.5),
        time="5 min",
        interval="5 min",
        effects=["deformation", "hardening"],
        mill={"preset": "spex-8000"},
        seed=0,
    )
    assert Engine(two_species).run().attrs["kernel"] == "numpy"
    assert Engine(scene(time="5 min")).run().attrs["kernel"] == "compiled"


def test_compiled_on_a_scene_it_cannot_run_is_a_parameter_error():
    with pytest.raises(ParameterError, match=r"numerics\.kernel.*'reoxidation'"):
        scenes.scene(
            time="5 min",
            interval="5 min",
            atmosphere="air",
            effects=["deformation", "welding", "reoxidation"],
            mill={"preset": "spex-8000"},
            numerics={"kernel": "compiled"},
        )


def test_without_a_compiler_auto_warns_and_uses_numpy(monkeypatch):
    monkeypatch.setattr(stepper, "_library", None)
    monkeypatch.setattr(stepper, "_failure", None)
    monkeypatch.setattr(build, "compiler", lambda: None)
    monkeypatch.setattr(engine_module, "_warned", False)  # it warns once per process
    with pytest.warns(RuntimeWarning, match="no C compiler"):
        assert choose_kernel(scene()) == ("numpy", "the C kernel is unavailable: " + failure())
    with pytest.raises(RuntimeError, match="unavailable: no C compiler"):
        choose_kernel(scene().with_numerics(kernel="compiled"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert choose_kernel(scene().with_numerics(kernel="numpy"))[0] == "numpy"
