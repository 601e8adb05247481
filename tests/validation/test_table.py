"""The README's validation table and tests/validation/test_validation.py list the same rows."""

import re
from pathlib import Path

HERE = Path(__file__).resolve().parent
README = HERE.parents[1] / "README.md"


def table_ids() -> list[str]:
    section = README.read_text().split("## Validation", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"^\| (V\d\d) \|", section, flags=re.MULTILINE)


def validation_test_ids() -> list[str]:
    source = (HERE / "test_validation.py").read_text()
    return sorted(f"V{n}" for n in re.findall(r"^def test_v(\d\d)_", source, flags=re.MULTILINE))


def test_every_row_of_the_table_is_a_test_and_every_test_a_row():
    rows = table_ids()
    assert len(rows) == len(set(rows)) and rows == sorted(rows)
    assert rows == validation_test_ids()
