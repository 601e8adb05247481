"""Effect `deformation`: Eqs. 1, 4 and 19-21 at each caught particle's radial position."""

import numpy as np

from model.physics.collision import collide
from model.physics.contact import centre_approach, coating_strain, strain_rate
from model.physics.geometry import shape_after_strain, thinnest_shape_factor
from model.physics.mills.speeds import caught_speed_atoms
from model.processes.base import Counter, Process
from model.processes.common import is_ductile, radius


class Deformation(Process):
    """Approach, strain and flattening of the caught particles.

    A caught pair sits at radius r = r0 U^(1/2) with U uniform (area-uniform over the
    deformed zone r0^2 = R alpha0 of the coating), so alpha(r) = alpha0_i - U alpha0:
    alpha0 from the coating's mean hardness sets the zone, alpha0_i from the particle's
    own hardness its response (harder particles deform less, Section III).  Oblique
    impacts scale the profile by `approach_factor` (effect impact_angle, Eq. A20).
    Brittle particles take the strain (for Eq. 13) but do not flatten.
    """

    reads = (
        "hardness",
        "shape",
        "volume",
        "position",
        "coating_hardness",
        "approach_factor",
        "tan_theta",
    )
    writes = ("shape", "strain", "radius", "speed_factor")
    properties = ("ductile", "steady_crystallite_size")
    counters = {
        "validity_approach_reaches_coating": Counter(
            "particle-impacts whose approach (Eq. 1) reached 95 % of the coating thickness; "
            "strain capped (Eq. 4)",
            "domain",
        ),
        "validity_media_hardness_reached": Counter(
            "particle-impacts of powder as hard as the grinding media", "domain"
        ),
        "validity_dynamic_fracture_regime": Counter(
            "particle-impacts at strain rates above the dynamic-fracture limit, where the "
            "collision analysis does not apply",
            "domain",
        ),
        "validity_shape_factor_floor": Counter(
            "particle-impacts that flattened a particle to the shape-factor floor (1e-6)", "domain"
        ),
        "validity_flake_below_crystallites": Counter(
            "particle-impacts that flattened a particle thinner (2b) than "
            "physics.min_crystallites steady crystallites",
            "information",
        ),
        "validity_particle_larger_than_ball": Counter(
            "particle-impacts of particles larger (volume-equivalent diameter) than the balls",
            "domain",
        ),
        "validity_particle_thicker_than_coating": Counter(
            "particle-impacts of particles thicker (2b) than the coating; Eq. 4 used their thickness",
            "information",
        ),
    }

    def allocate(self, engine):
        mill, physics = engine.scene.mill, engine.scene.physics
        self.mill = mill
        # A spread of impact speeds (docs/model.md 5.5): each collision draws its speed.
        self.speeds = caught_speed_atoms(mill)
        self.stream = engine.streams["speeds"] if self.speeds is not None else None
        self.max_strain = physics.max_impact_strain
        self.rate_limit = physics.dynamic_strain_rate_limit
        self.thinnest = physics.min_crystallites  # steady crystallites across 2b; 0: uncounted

    def impact(self, ctx):
        engine, mill, pop, slots = self.engine, self.mill, self.engine.pop, ctx.slots
        hardness = pop["hardness"][slots]
        # The collision through the coating (head-on approach: `factor` scales the whole
        # profile below) sets the zone and the compression time.
        hit = collide(
            mill.impact_velocity,
            mill.ball_radius,
            mill.ball_density,
            ctx.coating_hardness,
            mill.coating_thickness,
            tan_theta=ctx.values.get("tan_theta", 0.0),
            max_strain=self.max_strain,
        )
        own = centre_approach(mill.impact_velocity, mill.ball_radius, mill.ball_density, hardness)
        factor = ctx.values.get("approach_factor", 1.0)
        if self.speeds is not None:  # Eq. 1: the approach scales with the impact speed
            draws = self.stream.random(pop.n)[ctx.key]  # shared by the members of a pair
            speed = ctx.values["speed_factor"] = self.speeds[(draws * len(self.speeds)).astype(int)]
            factor = factor * speed
        alpha = factor * np.maximum(own - ctx.values["position"] * hit.approach, 0.0)
        # Volumes do not change until the events at the end of the step: one radius for all.
        rad = ctx.values["radius"] = radius(pop.volume[slots])
        # A particle thicker than the coating is the coating where it lies (Eq. 4 with its 2b).
        thickness = 2.0 * rad * np.square(np.cbrt(pop["shape"][slots]))  # 2b, Eq. 18
        thick = thickness > mill.coating_thickness
        strain = coating_strain(
            alpha, np.maximum(thickness, mill.coating_thickness), self.max_strain
        )
        ctx.values["strain"] = strain.value
        engine.count("validity_approach_reaches_coating", strain.clamped)
        engine.count("validity_particle_thicker_than_coating", thick)
        engine.count("validity_particle_larger_than_ball", rad > mill.ball_radius)
        engine.count("validity_media_hardness_reached", hardness >= mill.media_hardness)
        rate = strain_rate(strain.value, hit.duration)
        engine.count("validity_dynamic_fracture_regime", rate > self.rate_limit)
        ductile = is_ductile(ctx)
        shape = shape_after_strain(pop["shape"][slots], strain.value)
        pop["shape"][slots] = np.where(ductile, shape.value, pop["shape"][slots])
        engine.count("validity_shape_factor_floor", shape.clamped & ductile)
        if self.thinnest:  # flakes thinner than a few crystallites, counted (docs/model.md 6.2)
            thinnest = self.thinnest * ctx.mix("steady_crystallite_size")
            engine.count(
                "validity_flake_below_crystallites",
                (shape.value < thinnest_shape_factor(rad, thinnest)) & ductile,
            )
