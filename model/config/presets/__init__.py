"""Material and mill presets, read from the TOML files beside this module.

Each preset value is a table {value, kind, source}; `load` returns the values in SI and
keeps kind and source for documentation (`masweep show`, docs/model.md).
"""

import tomllib
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from model.config.parameters import AGENT_FIELDS, BALL_FIELDS, MILL_FIELDS, SPECIES_FIELDS, Field
from model.config.quantities import to_si

_HERE = Path(__file__).parent


@dataclass(frozen=True)
class PresetValue:
    value: object  # SI float, or str / bool
    kind: str
    source: str


def convert(field: Field, raw):
    """A preset or campaign value in SI: quantities parsed, other kinds passed through."""
    if field.unit is None or isinstance(raw, bool):
        return raw
    if isinstance(raw, int | float):
        return float(raw) if field.unit == "1" else to_si(str(raw), field.unit)
    return to_si(str(raw), field.unit)


@cache
def _load(filename: str) -> dict[str, dict[str, PresetValue]]:
    fields = {
        "mills.toml": MILL_FIELDS,
        "materials.toml": SPECIES_FIELDS,
        "balls.toml": BALL_FIELDS,
        "agents.toml": AGENT_FIELDS,
    }[filename]
    with open(_HERE / filename, "rb") as handle:
        data = tomllib.load(handle)
    presets = {}
    for name, table in data.items():
        presets[name] = {
            key: PresetValue(convert(fields[key], entry["value"]), entry["kind"], entry["source"])
            for key, entry in table.items()
            if key != "description"
        }
    return presets


def materials() -> dict[str, dict[str, PresetValue]]:
    return _load("materials.toml")


def mills() -> dict[str, dict[str, PresetValue]]:
    return _load("mills.toml")


def balls() -> dict[str, dict[str, PresetValue]]:
    return _load("balls.toml")


def agents() -> dict[str, dict[str, PresetValue]]:
    return _load("agents.toml")
