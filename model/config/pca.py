"""A scene's process control agent: [scene.pca], an agent preset and its amount."""

import re

from model.config import presets
from model.config.errors import ParameterError, suggest
from model.config.parameters import PCA_FIELDS
from model.config.values import as_table, convert_value, reject_unknown

#: "2 wt%" is 2 % of the powder's mass: the agent's amount is a mass fraction.
_WEIGHT_PERCENT = re.compile(r"\s*wt\s*%\s*$")


def resolve_pca(raw, path: str) -> dict | None:
    """The agent's fields in SI (the preset's, with the table's overrides), or None."""
    if raw is None:
        return None
    table = dict(as_table(raw, path))
    reject_unknown(table, PCA_FIELDS, path)
    name = table.get("agent")
    if name is None:
        raise ParameterError(f"{path}.agent", "missing: name a process control agent")
    known = presets.agents()
    if not isinstance(name, str) or name not in known:
        raise ParameterError(
            f"{path}.agent",
            f"unknown process control agent {name!r}"
            + (suggest(name, known) or f" (valid: {', '.join(known)})"),
        )
    if "amount" not in table:
        raise ParameterError(f"{path}.amount", "missing: the agent's mass fraction, e.g. '2 wt%'")
    if isinstance(table["amount"], str):
        table["amount"] = _WEIGHT_PERCENT.sub(" %", table["amount"])
    values = {key: entry.value for key, entry in known[name].items()}
    values.update(
        {
            key: convert_value(PCA_FIELDS[key], value, f"{path}.{key}")
            for key, value in table.items()
        }
    )
    return {field: values[field] for field in PCA_FIELDS}
