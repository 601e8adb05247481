"""A campaign's parsed TOML written back as TOML (the standard library only reads TOML).

Campaign files hold tables, arrays of tables, and keys with text, numbers, booleans and
arrays of those: all this writes.  JSON's string escapes are TOML's, so text is written
with json.dumps.
"""

import json
import math
import re
from collections.abc import Mapping

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def dumps(data: Mapping) -> str:
    return "\n".join(_table(data, (), None)).lstrip("\n") + "\n"


def _table(table: Mapping, path: tuple[str, ...], header: str | None) -> list[str]:
    """The lines of one table: its header, its keys, then its tables and arrays of tables.
    `header` None: a table headed only if it holds keys of its own (or nothing at all)."""
    scalars = {k: v for k, v in table.items() if not _is_table(v) and not _is_table_array(v)}
    if header is None and path and (scalars or not table):
        header = f"[{_path(path)}]"
    lines = ["", header] if header else []
    lines += [f"{_key(k)} = {_value(v)}" for k, v in scalars.items()]
    for key, value in table.items():
        if _is_table(value):
            lines += _table(value, (*path, key), None)
        elif _is_table_array(value):
            for item in value:
                lines += _table(item, (*path, key), f"[[{_path((*path, key))}]]")
    return lines


def _is_table(value) -> bool:
    return isinstance(value, Mapping)


def _is_table_array(value) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(v, Mapping) for v in value)


def _path(path) -> str:
    return ".".join(_key(part) for part in path)


def _key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else json.dumps(key)


def _value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} as TOML")
