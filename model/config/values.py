"""One raw campaign value (text with units, number, flag) turned into a checked SI value."""

from collections.abc import Mapping

from model.config import presets
from model.config.errors import ParameterError, suggest
from model.config.parameters import Field
from model.config.quantities import QuantityError


def convert_value(field_: Field, raw, path: str):
    """Convert one raw value (text with units, number, bool) to SI and check its range."""
    if field_.unit is None:
        expected = {str: str, bool: bool, int: int}[field_.kind]
        if field_.kind is int and isinstance(raw, float) and raw.is_integer():
            raw = int(raw)
        if not isinstance(raw, expected) or (expected is int and isinstance(raw, bool)):
            raise ParameterError(path, f"must be {kind_name(field_.kind)}, not {raw!r}")
        value = raw
    elif isinstance(raw, bool) or not isinstance(raw, str | int | float):
        raise ParameterError(path, f"must be a quantity such as '2.4 mm', not {raw!r}")
    elif isinstance(raw, int | float) and field_.unit != "1":
        raise ParameterError(path, f"{raw!r} has no unit; write it with units, in {field_.unit}")
    else:
        try:
            value = presets.convert(field_, raw)
        except QuantityError as exc:
            raise ParameterError(path, str(exc)) from None
    value = snap_to_bounds(field_, value)
    problem = field_.check(value)
    if problem and field_.choices:
        problem += suggest(value, field_.choices, listing=False)  # the check lists them
    if problem:
        raise ParameterError(path, f"{problem} (got {raw!r})")
    return value


def snap_to_bounds(field_: Field, value):
    """A value a rounding error beyond an inclusive bound is the bound ("90 deg" parsed to 15
    digits is a hair above pi/2)."""
    if field_.kind is not float or not isinstance(value, float):
        return value

    def close(bound):
        return abs(value - bound) <= 1e-12 * max(abs(bound), 1e-300)

    if field_.maximum is not None and value > field_.maximum and close(field_.maximum):
        return float(field_.maximum)
    low = field_.minimum
    if low is not None and not field_.exclusive_minimum and value < low and close(low):
        return float(low)
    return value


def kind_name(kind) -> str:
    return {str: "text", bool: "true or false", int: "a whole number"}[kind]


def as_table(raw, path: str) -> Mapping:
    if not isinstance(raw, Mapping):
        raise ParameterError(path, f"must be a table, not {raw!r}")
    return raw


def reject_unknown(table: Mapping, allowed, path: str):
    for key in table:
        if key not in allowed:
            raise ParameterError(
                f"{path}.{key}", "unknown key" + suggest(key, allowed, everything=fields_hint(path))
            )


def fields_hint(path: str) -> str:
    """Where to see every field a table may hold: `masweep fields <group>`."""
    group = path.split(".")[1] if path.count(".") else ""
    group = "species" if group == "powder" else group
    return f"`masweep fields {group}` lists them all".replace("  ", " ")
