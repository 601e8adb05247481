"""Cold welding (Section V, Eqs. 5-9).

Symbols: r_p radius of the potential weld region, x = Delta S / S_f the fraction of a
particle's surface that is exposed metal, J the matching constant (0.75, Mohamed and
Washburn), phi_d = n_d r_d^2 / r_p^2 the fraction of the weld region covered by
dispersoids, sigma_u the weld strength, H the hardness, delta the elastic compliance,
R_p the volume-equivalent radius, tan(theta) the (slip-limited) impact obliquity.

For two particles with different exposed fractions the matching fraction J x^2 is read
as J x1 x2: the product of the chances that a point of the interface is clean on each.
"""

import numpy as np

from model.physics.bounds import Clamped
from model.physics.collision import PLASTIC_COMPLIANCE_RATIO, obliquity

MATCHING_CONSTANT = 0.75
#: A bared fraction at or below this is the rounding error of a surface recomputed unchanged
#: (a brittle or unstrained particle): no metal is bared.
EXPOSED_ROUNDING = 1e-12


def exposed_fraction(area_before, area_after):
    """Delta S / S_f = (S_f - S_i) / S_f: metal bared by growth of the surface (oxide area fixed)."""
    return np.maximum(area_after - area_before, 0.0) / area_after


def beyond_rounding(fraction):
    """A bared fraction, with rounding errors (at most EXPOSED_ROUNDING) taken as none.

    Eq. 10 divides by the bared fraction and the weld criteria ask whether there is any:
    one rounding error must not count as bared metal.
    """
    return np.where(fraction > EXPOSED_ROUNDING, fraction, 0.0)


def dispersoid_area_fraction(count, dispersoid_radius, plastic_radius):
    """The dispersoid term of Eqs. 5 and 7: n_d r_d^2 / r_p^2."""
    return count * np.square(dispersoid_radius / plastic_radius)


def interface_dispersoid_fraction(fraction_1, fraction_2):
    """Share of an interface covered by dispersoids from either face: 1 - (1 - phi_1)(1 - phi_2).

    A random section through a particle shows its dispersoid volume fraction as area
    (Delesse); dispersoids on either face obstruct the metal contact.
    """
    return 1.0 - (1.0 - fraction_1) * (1.0 - fraction_2)


def weld_area(
    plastic_radius,
    exposed_1,
    exposed_2,
    dispersoid_fraction=0.0,
    matching_constant=MATCHING_CONSTANT,
) -> Clamped:
    """Eq. 5: A_w = pi r_p^2 [J x1 x2 - n_d r_d^2 / r_p^2].

    Where the dispersoid term exceeds the matching term the printed area is negative;
    there is no metal contact, so A_w = 0 and `clamped` marks the weld as blocked.
    """
    fraction = matching_constant * exposed_1 * exposed_2 - dispersoid_fraction
    blocked = fraction < 0.0
    return Clamped(np.pi * np.square(plastic_radius) * np.maximum(fraction, 0.0), blocked)


def weld_force(area, weld_strength):
    """Eq. 6: F_w = A_w sigma_u."""
    return area * weld_strength


def weld_strength(strength_1, strength_2):
    """Section V: the weld is as strong as the weaker of the two materials."""
    return np.minimum(strength_1, strength_2)


def elastic_recovery_force(
    plastic_radius,
    hardness,
    particle_radius,
    delta,
    dispersoid_fraction=0.0,
    tan_theta=0.0,
    C=PLASTIC_COMPLIANCE_RATIO,
):
    """Eq. 7: N_e = pi r_p^2 H [phi_d + pi^4 / (6 (1 + 3C^2 tan^2)^(1/2)) (R_p/r_p)^2 delta^2 H^2].

    With C = 2/3 the obliquity factor is the printed 1 + 1.33 tan^2(theta).
    """
    elastic = (
        np.pi**4
        / (6.0 * np.sqrt(obliquity(tan_theta, C)))
        * np.square(particle_radius / plastic_radius)
        * np.square(delta * hardness)
    )
    return np.pi * np.square(plastic_radius) * hardness * (dispersoid_fraction + elastic)


def shear_force(plastic_radius, hardness, tan_theta=0.0, C=PLASTIC_COMPLIANCE_RATIO):
    """Eq. 8: T_b = pi r_p^2 H (C^2 tan^2 / (1 + 3C^2 tan^2))^(1/2); C^2 = 0.44 as printed."""
    t2 = np.square(tan_theta)
    return (
        np.pi * np.square(plastic_radius) * hardness * np.sqrt(C**2 * t2 / obliquity(tan_theta, C))
    )


def weld_holds(weld, recovery, shear):
    """Eq. 9: the particles stay welded if F_w^2 >= N_e^2 + 3 T_b^2."""
    return np.square(weld) >= np.square(recovery) + 3.0 * np.square(shear)
