"""Effect `impact_angle`: oblique collisions (Appendix A; tangential terms of Eqs. 7-8)."""

import numpy as np

from model.physics.collision import (
    PLASTIC_COMPLIANCE_RATIO,
    effective_tangent,
    oblique_approach_factor,
)
from model.physics.mills.angles import caught_angle_table, caught_angles
from model.processes.base import Process


class ImpactAngles(Process):
    """Draws each collision's impact angle and passes on its consequences.

    "isotropic": the impact parameter is uniform over the cross-section of the ball
    pair, so sin(theta) = U^(1/2) over collisions, and a caught pair's angle is drawn from
    that law weighted by the zone factor (model.physics.mills.angles); "fixed": every
    collision at mill.impact_angle.  The pair's approach is scaled by Eq. A20's cos(theta)
    (1 + 3C^2 tan^2)^(1/4), and the slip-limited tan(theta) enters the weld criterion
    (Eqs. 7-8).
    """

    writes = ("tan_theta", "approach_factor")

    def allocate(self, engine):
        self.mill = engine.scene.mill
        self.stream = engine.streams["angles"]
        self.table = caught_angle_table(self.mill)

    def impact(self, ctx):
        mill = self.mill
        if self.table is not None:  # one draw per pair, shared by its members
            theta = caught_angles(self.table, self.stream.random(self.engine.pop.n)[ctx.key])
        else:
            theta = np.full(len(ctx.slots), mill.impact_angle)
        ctx.values["tan_theta"] = effective_tangent(
            theta, PLASTIC_COMPLIANCE_RATIO, mill.friction_coefficient
        )
        ctx.values["approach_factor"] = oblique_approach_factor(
            theta, PLASTIC_COMPLIANCE_RATIO, mill.friction_coefficient
        )
