"""The paper's Table A1 (current model) and masweep's values of it through the public API.

Table A1: approach 26 um, contact radius 177 um, strain 0.3, impact duration 2.44e-5 s,
for v = 3.9 m/s, R = 0.24 cm, a 100 um Cu coating and H = 1 GPa, with the (unprinted)
steel ball density 7.86 g/cm3 (docs/sources.md 1.1).
"""

from model.config.quantities import to_si
from model.physics.collision import compression_duration, plastic_stage_frequency
from model.physics.contact import centre_approach, coating_strain, contact_radius

TABLE_A1 = {"approach": 26e-6, "contact_radius": 177e-6, "strain": 0.3, "duration": 2.44e-5}
TOLERANCE = 0.02


def table_a1_from_the_api() -> dict:
    velocity = to_si("3.9 m/s", "m/s")
    radius = to_si("0.24 cm", "m")
    coating = to_si("100 um", "m")
    hardness = to_si("1 GPa", "Pa")
    density = to_si("7.86 g/cm3", "kg/m^3")
    approach = centre_approach(velocity, radius, density, hardness)
    return {
        "approach": approach,
        "contact_radius": contact_radius(approach, radius),
        "strain": coating_strain(approach, coating).value,
        "duration": compression_duration(plastic_stage_frequency(radius, density, hardness)),
    }
