"""The paper's Table A1, reproduced through the public API and through `masweep collision`.

Table A1 (current model): approach 26 um, contact radius 177 um, strain 0.3, impact
duration 2.44e-5 s, for v = 3.9 m/s, R = 0.24 cm, a 100 um Cu coating and H = 1 GPa.
The ball density (steel, 7.86 g/cm3) is not printed; docs/sources.md 1.1 shows it is the one
that reproduces the table.
"""

import json

import pytest
from support.table_a1 import TABLE_A1, TOLERANCE, table_a1_from_the_api
from typer.testing import CliRunner

from model.physics.contact import coating_strain
from sweep.cli import app


@pytest.mark.parametrize("quantity", sorted(TABLE_A1))
def test_table_a1_through_the_api(quantity):
    assert table_a1_from_the_api()[quantity] == pytest.approx(TABLE_A1[quantity], rel=TOLERANCE)


def test_table_a1_strain_is_not_clamped():
    assert not coating_strain(26.2e-6, 100e-6).clamped


@pytest.mark.parametrize("quantity", sorted(TABLE_A1))
def test_table_a1_through_the_cli(quantity):
    result = CliRunner().invoke(
        app,
        [
            "collision",
            "--velocity",
            "3.9m/s",
            "--ball-radius",
            "0.24cm",
            "--coating",
            "100um",
            "--hardness",
            "1GPa",
            "--ball-density",
            "7.86g/cm3",
            "--json",
        ],
    )
    assert result.exit_code == 0, result.stderr
    assert json.loads(result.stdout)[quantity] == pytest.approx(TABLE_A1[quantity], rel=TOLERANCE)
