"""`masweep fields` covers every field of the parameter table, with its unit, range,
default or preset values and meaning."""

import pytest
from typer.testing import CliRunner

from model.config import parameters
from model.config.parameters import (
    MATERIAL_FIELDS,
    MILL_FIELDS,
    NUMERICS_FIELDS,
    PCA_FIELDS,
    PHYSICS_FIELDS,
    SCENE_FIELDS,
    SPECIES_FIELDS,
    Field,
)
from sweep.cli import app

TABLES = {
    "scene": ("", SCENE_FIELDS),
    "mill": ("mill.", MILL_FIELDS),
    "species": (
        "powder.<material>.",
        {n: f for n, f in SPECIES_FIELDS.items() if n not in MATERIAL_FIELDS},
    ),
    "material": ("powder.<material>.", MATERIAL_FIELDS),
    "numerics": ("numerics.", NUMERICS_FIELDS),
    "physics": ("physics.", PHYSICS_FIELDS),
    "pca": ("pca.", PCA_FIELDS),
}


def listing(*args) -> list[str]:
    result = CliRunner().invoke(app, ["fields", *args])
    assert result.exit_code == 0, result.output
    return result.stdout.splitlines()


def entry(lines: list[str], path: str) -> list[str]:
    """The three lines of one field: path, unit and range; meaning; default."""
    heads = [i for i, line in enumerate(lines) if line.startswith(f"  {path}  [")]
    assert len(heads) == 1, f"{path} listed {len(heads)} times"
    return lines[heads[0] : heads[0] + 3]


@pytest.mark.parametrize("group", TABLES)
def test_every_field_of_the_table_is_listed_with_unit_range_default_and_meaning(group):
    prefix, table = TABLES[group]
    lines = listing(group)
    assert sum(line.startswith("  ") and "  [" in line for line in lines) >= len(table)
    for name, field in table.items():
        head, meaning, default = entry(lines, prefix + name)
        unit = field.unit or {str: "text", bool: "true/false", int: "count"}[field.kind]
        assert f"[{unit}]" in head
        if field.choices:
            assert head.endswith("one of " + ", ".join(field.choices))
        if field.maximum is not None:
            bound = int(field.maximum) if field.kind is int else f"{field.maximum:g}"
            assert head.endswith(f"<= {bound}")
        assert meaning.strip() == field.doc
        assert default.strip(), f"{name}: no default"


def test_the_listing_shows_defaults_and_presets_as_the_table_holds_them():
    lines = listing()
    assert entry(lines, "numerics.particles")[2].strip() == "default 4096"
    assert entry(lines, "physics.strength")[2].strip() == "default flow"
    # Cu's density, 8930 kg/m^3 in presets/materials.toml
    assert "Cu 8930 kg/m^3" in entry(lines, "powder.<material>.density")[2]
    assert "spex-8000 17.67 Hz" in entry(lines, "mill.frequency")[2]  # 1060 1/min
    assert "derived" in entry(lines, "mill.impact_velocity")[2]


def test_a_field_added_to_the_table_is_listed_without_touching_the_command(monkeypatch):
    monkeypatch.setitem(PHYSICS_FIELDS, "new_knob", Field("J", "a knob", minimum=0.0, maximum=2.0))
    monkeypatch.setitem(parameters.PHYSICS_DEFAULTS, "new_knob", 1.5)
    head, meaning, default = entry(listing("physics"), "physics.new_knob")
    assert head == "  physics.new_knob  [J]  0 < x <= 2"
    assert meaning.strip() == "a knob" and default.strip() == "default 1.5 J"


def test_an_unknown_group_lists_the_groups():
    result = CliRunner().invoke(app, ["fields", "powder"])
    assert result.exit_code == 2
    assert "unknown group 'powder'" in result.stderr
    for group in TABLES:
        assert group in result.stderr.split("valid: ")[1]
