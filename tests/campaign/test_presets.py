"""The preset files: every value sourced and classified, and the loader's SI conversion."""

import tomllib
from pathlib import Path

import pytest

from model.config import presets

PRESET_DIR = Path(presets.__file__).parent
KINDS = {"measured", "paper", "estimate", "calibration", "convention"}


def raw(filename: str) -> dict:
    with open(PRESET_DIR / filename, "rb") as handle:
        return tomllib.load(handle)


def entries() -> list:
    return list(_entries())


def _entries():
    for filename in ("materials.toml", "mills.toml", "balls.toml"):
        for name, table in raw(filename).items():
            for key, entry in table.items():
                if key != "description":
                    yield pytest.param(entry, id=f"{filename}:{name}.{key}")


@pytest.mark.parametrize("entry", entries())
def test_every_value_has_value_kind_and_source(entry):
    assert isinstance(entry, dict) and set(entry) == {"value", "kind", "source"}
    assert entry["kind"] in KINDS
    assert isinstance(entry["source"], str) and entry["source"].strip()


def test_materials_present():
    assert {"Cu", "Ni", "Fe", "Al", "Nb", "Y2O3"} <= set(raw("materials.toml"))


def test_mills_present():
    assert {"spex-8000", "attritor", "planetary"} <= set(raw("mills.toml"))


def test_mill_presets_set_knobs_and_leave_the_kinematics_to_derive():
    """A preset says what a miller sets; impact velocity, collision frequency and coating
    follow from it (docs/model.md 5), so none of them is a preset value."""
    for name, table in raw("mills.toml").items():
        assert table["type"]["value"] in ("shaker", "planetary", "attritor"), name
        assert not {"impact_velocity", "collision_frequency", "coating_thickness"} & set(table)
        assert "ball_material" in table and "ball_to_powder_ratio" in table, name


def test_every_mill_calibration_names_what_it_was_calibrated_to():
    calibrations = [
        (name, key, entry)
        for name, table in raw("mills.toml").items()
        for key, entry in table.items()
        if key != "description" and entry["kind"] == "calibration"
    ]
    assert {(name, key) for name, key, _ in calibrations} == {
        ("attritor", "fluctuation_ratio"),
        ("attritor", "impact_share"),
        ("spex-8000", "impact_share"),
    }
    for _, _, entry in calibrations:
        assert len(entry["source"]) > 40  # says what figure it reproduces


@pytest.mark.parametrize(
    ("material", "field", "si"),
    [
        ("Cu", "density", 8930.0),  # 8.93 g/cm3 = 8.93e-3 kg / 1e-6 m3
        ("Cu", "elastic_modulus", 125e9),
        ("Cu", "hardness", 0.49e9),
        ("Cu", "tensile_strength", 220e6),
        ("Cu", "fracture_toughness", 110e6),  # 110 MPa m^1/2 in Pa m^1/2
        ("Cu", "poisson_ratio", 0.34),
        ("Y2O3", "density", 5020.0),
        ("Y2O3", "fracture_strain", 8.3e-4),
    ],
)
def test_material_loader_converts_to_si(material, field, si):
    assert presets.materials()[material][field].value == pytest.approx(si, rel=1e-12)


@pytest.mark.parametrize(
    ("mill", "field", "si"),
    [
        ("spex-8000", "ball_radius", 6.35e-3),  # 1/2 in balls
        ("spex-8000", "frequency", 1060.0 / 60.0),  # 1060 cycles a minute in Hz
        ("spex-8000", "stroke", 0.05),  # 5 cm
        ("spex-8000", "vial_length", 0.057),
        ("attritor", "powder_charge", 0.1),  # 100 g
        ("attritor", "rotation_speed", 5.0),  # 300 rpm = 300 turns / 60 s: 5 Hz, not 31.4
        ("planetary", "rotation_speed", 5.0),
        ("planetary", "speed_ratio", -2.0),
        ("planetary", "ball_radius", 5e-3),
    ],
)
def test_mill_loader_converts_to_si(mill, field, si):
    assert presets.mills()[mill][field].value == pytest.approx(si, rel=1e-12)


@pytest.mark.parametrize(
    ("material", "field", "si"),
    [
        ("hardened-steel", "density", 7860.0),  # the steel that reproduces Table A1
        ("hardened-steel", "hardness", 7.5e9),
        ("wc-co", "density", 14900.0),
        ("zirconia", "elastic_modulus", 210e9),
    ],
)
def test_ball_loader_converts_to_si(material, field, si):
    assert presets.balls()[material][field].value == pytest.approx(si, rel=1e-12)


def test_every_ball_material_is_harder_than_every_powder_starts():
    """The paper assumes media harder than the powder; every pairing of presets keeps it."""
    softest_media = min(b["hardness"].value for b in presets.balls().values())
    hardest_metal = max(
        m["hardness"].value for m in presets.materials().values() if m["ductile"].value
    )
    assert softest_media > hardest_metal


def test_loader_keeps_kind_and_source_and_passes_text_and_booleans():
    cu = presets.materials()["Cu"]
    assert cu["voce_strain"].kind == "calibration"
    assert cu["density"].source == raw("materials.toml")["Cu"]["density"]["source"]
    assert cu["ductile"].value is True and presets.materials()["Y2O3"]["ductile"].value is False
    assert cu["hardness_law"].value == "hall_petch"
