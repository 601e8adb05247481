"""The compiled kernel's gate (model/engine/compiled/gate.py): one table that lists every
effect, hardness law, reading and setting the model knows, as kernel.c implements it or
not, and `auto` running everything else on numpy with the reason, never an exception.

`gaps()` is what the model knows and the table does not list: the next effect, law or
reading added cannot slip through, because it is a gap until someone decides, in the
table, whether kernel.c implements it.  Until then `unsupported` sends it to numpy.
"""

import dataclasses
import re
import warnings
from pathlib import Path

import pytest
from support import scenes
from support.scenes import species

from model.config.parameters import (
    MILL_FIELDS,
    NUMERICS_FIELDS,
    PHYSICS_DEFAULTS,
    PHYSICS_FIELDS,
    SPECIES_FIELDS,
    Field,
)
from model.effects import EFFECTS
from model.engine import Engine
from model.engine.compiled import build, gate, stepper
from model.engine.compiled.build import SOURCE
from model.engine.engine import choose_kernel
from model.physics import geometry, hardening
from model.physics.hardening import HARDNESS_LAWS, HardnessLaw
from sweep.campaign import load_campaign

CAMPAIGNS = Path(__file__).resolve().parents[2] / "campaigns"
GROUPS = {"mill": MILL_FIELDS, "powder": SPECIES_FIELDS, "numerics": NUMERICS_FIELDS}


def gaps() -> list[str]:
    """Every effect, law, reading and setting the model knows that the gate does not list."""
    missing = [f"effect {name!r}" for name in EFFECTS if name not in gate.EFFECTS]
    missing += [f"hardness law {law!r}" for law in HARDNESS_LAWS if law not in gate.HARDNESS_LAWS]
    for name, field in PHYSICS_FIELDS.items():
        if field.choices:
            known = gate.READINGS.get(name, {})
            missing += [f"physics.{name} = {v!r}" for v in field.choices if v not in known]
        elif f"physics.{name}" not in gate.SETTINGS:
            missing.append(f"physics.{name}")
    for group, fields in GROUPS.items():
        missing += [
            f"{group}.{name}"
            for name in fields
            if name != "hardness_law" and f"{group}.{name}" not in gate.SETTINGS
        ]
    return missing


def stale() -> list[str]:
    """What the gate lists that the model does not know (a renamed or removed entry)."""
    known = {f"physics.{name}" for name, field in PHYSICS_FIELDS.items() if not field.choices}
    known |= {f"{g}.{name}" for g, fields in GROUPS.items() for name in fields}
    listed = [f"effect {name!r}" for name in gate.EFFECTS if name not in EFFECTS]
    listed += [f"hardness law {law!r}" for law in gate.HARDNESS_LAWS if law not in HARDNESS_LAWS]
    for name, values in gate.READINGS.items():
        choices = PHYSICS_FIELDS[name].choices if name in PHYSICS_FIELDS else ()
        listed += [f"physics.{name} = {v!r}" for v in values if v not in (choices or ())]
    return listed + [setting for setting in gate.SETTINGS if setting not in known]


def test_the_gate_lists_every_effect_law_reading_and_setting_the_model_knows():
    assert gaps() == []


def test_the_gate_lists_nothing_the_model_does_not_know():
    assert stale() == []


def test_a_setting_kernel_c_does_not_take_belongs_to_an_effect_it_does_not_implement():
    for setting, taken in gate.SETTINGS.items():
        assert taken is True or gate.EFFECTS[taken] is False, setting


# --- something new: a gap, and run on numpy until the table says otherwise ------------------


def run_without_warnings(scene):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an ordinary unsupported scene gets no warning
        engine = Engine(scene)
        return engine, engine.run()


def test_a_new_hardness_law_is_a_gap_and_runs_on_numpy(monkeypatch):
    def halfway(strain, hardness, saturation_hardness):
        return 0.5 * (hardness + saturation_hardness) + 0.0 * strain

    law = HardnessLaw(halfway, ("hardness", "saturation_hardness"), "test only")
    monkeypatch.setitem(HARDNESS_LAWS, "halfway", law)
    assert gaps() == ["hardness law 'halfway'"]
    scene = scenes.scene(species("Cu", "25 um", hardness_law="halfway"), time="2 min")
    engine, ds = run_without_warnings(scene)
    assert engine.kernel == ds.attrs["kernel"] == "numpy"
    assert ds.attrs["kernel_reason"] == (
        "kernel.c cannot run this scene: it does not implement hardness law 'halfway'"
    )
    # (0.49 + 1.6) / 2 GPa for Cu from its first impact on (about eight impacts in 2 min)
    assert ds.hardness_p50.values[-1] == pytest.approx(1.045e9, rel=1e-12)


def test_a_new_reading_is_a_gap_and_runs_on_numpy(monkeypatch):
    field = PHYSICS_FIELDS["exposure"]
    wider = dataclasses.replace(field, choices=(*field.choices, "never_covered"))
    monkeypatch.setitem(PHYSICS_FIELDS, "exposure", wider)
    assert gaps() == ["physics.exposure = 'never_covered'"]
    scene = scenes.scene(
        scenes.CU_VOCE,
        time="2 min",
        physics={"exposure": "never_covered"},
    )
    engine, ds = run_without_warnings(scene)
    assert ds.attrs["kernel"] == "numpy"
    assert "physics.exposure = 'never_covered'" in ds.attrs["kernel_reason"]


def test_a_new_number_of_the_physics_is_a_gap_and_runs_on_numpy(monkeypatch):
    monkeypatch.setitem(PHYSICS_FIELDS, "new_constant", Field("1", "test only", minimum=0.0))
    monkeypatch.setitem(PHYSICS_DEFAULTS, "new_constant", 1.0)
    assert gaps() == ["physics.new_constant"]
    scene = scenes.scene(scenes.CU_VOCE, time="2 min")
    _, ds = run_without_warnings(scene)
    assert ds.attrs["kernel_reason"] == (
        "kernel.c cannot run this scene: it does not know physics.new_constant"
    )


FIVE = ["deformation", "hardening", "welding", "fracture", "lamellae"]


def _with_requirements(effect: str) -> list[str]:
    """`effect` with what it requires (lamellae, reoxidation, pca, dispersoids: a weld
    mechanism)."""
    needs = ["welding"] if effect in ("lamellae", "reoxidation", "pca", "dispersoids") else []
    return list(dict.fromkeys(["deformation", *needs, effect]))


# --- what the table says, the gate does ------------------------------------------------------


@pytest.mark.parametrize("name", [name for name in gate.EFFECTS if name != "deformation"])
def test_an_effect_kernel_c_lacks_runs_on_numpy_with_the_reason(name, monkeypatch):
    monkeypatch.setitem(gate.EFFECTS, name, False)
    scene = scenes.scene(
        species("Y2O3" if name == "dispersoids" else "Cu", "25 um"),  # one dispersoid species
        time="2 min",
        effects=_with_requirements(name),
        atmosphere="air" if name == "reoxidation" else "argon",
    )
    assert choose_kernel(scene) == (
        "numpy",
        f"kernel.c cannot run this scene: it does not implement effect {name!r}",
    )


def test_a_law_kernel_c_lacks_runs_on_numpy_with_the_reason(monkeypatch):
    monkeypatch.setitem(gate.HARDNESS_LAWS, "voce", False)
    cu, nb = (dict(s, hardness_law="voce") for s in scenes.CU_NB)
    scene = scenes.scene(cu, nb, time="2 min")
    assert choose_kernel(scene)[1] == (
        "kernel.c cannot run this scene: it does not implement hardness law 'voce'"
    )


def test_any_number_of_species_runs_compiled():
    three = (species("Cu", "25 um", 0.6), species("Nb", "20 um", 0.3), species("Y2O3", "5 um", 0.1))
    for powder in (scenes.CU_NB, scenes.NI_Y2O3, three):
        assert choose_kernel(scenes.scene(*powder, time="2 min"))[0] == "compiled"


#: Every effect kernel.c implements (the gate's table).
KERNEL_EFFECTS = [name for name, on in gate.EFFECTS.items() if on]


#: (effects, hardness law, physics) for each entry the table marks implemented.
IMPLEMENTED = (
    [(_with_requirements(name), "voce", {}) for name, on in gate.EFFECTS.items() if on]
    + [(KERNEL_EFFECTS, law, {}) for law, on in gate.HARDNESS_LAWS.items() if on]
    + [
        (KERNEL_EFFECTS, "voce", {name: value})
        for name, values in gate.READINGS.items()
        for value, on in values.items()
        if on
    ]
)


@pytest.mark.parametrize(("effects", "law", "physics"), IMPLEMENTED, ids=str)
def test_what_the_table_marks_implemented_runs_compiled(effects, law, physics):
    scene = scenes.scene(
        species("Y2O3" if "dispersoids" in effects else "Cu", "25 um", hardness_law=law),
        time="2 min",
        effects=effects,
        physics=physics,
        atmosphere="air" if "reoxidation" in effects else "argon",
    )
    assert choose_kernel(scene) == (
        "compiled",
        "numerics.kernel = 'auto' and kernel.c runs this scene",
    )


def test_a_setting_of_an_effect_kernel_c_lacks_does_not_stop_it():
    # friction and the impact angle matter only with impact_angle, which is off here
    scene = scenes.scene(
        scenes.CU_VOCE,
        time="2 min",
        mill={"friction_coefficient": "0.1", "impact_angle": "1 deg"},
    )
    assert gate.unsupported(scene) is None


# --- the constants kernel.c shares with Python ------------------------------------------------


def test_the_kernel_takes_its_shared_constants_from_python_only():
    source = SOURCE.read_text()
    for flag in gate.kernel_definitions():
        name = re.fullmatch(r"-D(\w+)=.+", flag).group(1)
        if not name.startswith(("LAW_", "EXPOSURE_")):  # codes: some only name the else branch
            assert re.search(rf"\b{name}\b", source), f"kernel.c does not use {name}"
        assert not re.search(rf"#define\s+{name}\b|\b{name}\s*=", source), f"kernel.c sets {name}"
    for literal in ("1e-6", "1e-2", "600.0", "1e-12"):  # the values, once written out in C
        assert literal not in source, literal


def test_the_shared_constants_are_the_python_values_and_codes():
    flags = dict(flag[2:].split("=") for flag in gate.kernel_definitions())
    assert float(flags["SHAPE_FACTOR_FLOOR"]) == geometry.SHAPE_FACTOR_FLOOR
    assert float(flags["SPHERE_SERIES_BELOW"]) == geometry.SPHERE_SERIES_BELOW
    assert float(flags["VOCE_DECAY_LIMIT"]) == hardening.VOCE_DECAY_LIMIT
    laws = [int(flags[f"LAW_{law.upper()}"]) for law in gate.HARDNESS_LAWS]
    modes = [int(flags[f"EXPOSURE_{mode.upper()}"]) for mode in gate.READINGS["exposure"]]
    assert laws == list(range(len(gate.HARDNESS_LAWS))) and modes == [0, 1, 2]
    # Tally.counters in the order stepper.py reads them back
    assert [int(flags[index]) for index in gate.COUNTERS.values()] == list(
        range(len(gate.COUNTERS))
    )
    assert int(flags["N_COUNTERS"]) == len(gate.COUNTERS) == len(stepper._Tally().counters)


def test_the_shared_constants_are_part_of_the_build_and_its_cache_key(monkeypatch):
    assert set(gate.kernel_definitions()) <= set(build.COMPILE_FLAGS)
    key = build._key("cc")
    monkeypatch.setattr(build, "COMPILE_FLAGS", (*build.COMPILE_FLAGS[:-1], "-DN_COUNTERS=99"))
    assert build._key("cc") != key


def test_the_kernel_raises_the_counters_of_the_processes_it_implements():
    scene = scenes.scene(*scenes.NI_Y2O3, time="2 min", effects=KERNEL_EFFECTS, atmosphere="air")
    assert set(gate.COUNTERS) == set(Engine(scene).counters)


# --- the shipped campaigns -------------------------------------------------------------------


@pytest.mark.parametrize("path", sorted(CAMPAIGNS.glob("*.toml")), ids=lambda p: p.stem)
def test_every_scene_of_every_shipped_campaign_runs_compiled(path):
    reasons = {entry.id: gate.unsupported(entry.scene) for entry in load_campaign(path).scenes}
    assert reasons and {scene_id: r for scene_id, r in reasons.items() if r is not None} == {}
