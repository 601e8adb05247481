"""Effects `welding` (A-A) and `encapsulation` (A-B-A): one program, decided per pair.

Each caught pair is the only weld candidate of its two members (they share a column of
the coating, Section V).  The mechanism is chosen per pair (docs/model.md):

- A-B-A, if `encapsulation` is on, the harder particle is harder than the softer by more
  than `physics.encapsulation_hardness_ratio` and smaller in volume: the soft particle
  closes over the hard one.  The bond is the soft metal's own (x_soft^2, sigma_u of the
  soft particle) against the hard particle's elastic recovery (its H, delta and shape).
- A-A otherwise, if `welding` is on: J x1 x2 of matching clean metal at the strength of
  the weaker particle, over the contact of the smaller particle (r_p = its c), against
  the elastic recovery at the pair's mean hardness and compliance (Eq. 7).

Either way the weld holds if Eq. 9 holds.
"""

import numpy as np

from model.appendix_a import PLASTIC_COMPLIANCE_RATIO, hertz_compliance
from model.contact import centre_approach, contact_radius
from model.effects.base import Process, Var
from model.effects.common import is_ductile, radius, strength
from model.geometry import semi_axes
from model.welding import (
    elastic_recovery_force,
    interface_dispersoid_fraction,
    shear_force,
    weld_area,
    weld_force,
    weld_holds,
)


class Coalescence(Process):
    reads = ("exposed_fraction", "hardness", "volume", "shape", "tan_theta", "dispersoid_fraction")

    def allocate(self, engine):
        scene = engine.scene
        self.aa = scene.has("welding")
        self.aba = scene.has("encapsulation")
        self.ratio = scene.physics.encapsulation_hardness_ratio
        self.matching = scene.physics.matching_constant
        self.printed = scene.physics.compliance == "printed"
        self.zone = scene.physics.weld_region == "plastic_zone"

    def output_vars(self, engine):
        variables = {}
        if self.aa:
            variables["weld_rate"] = Var(("time",), "s-1 kg-1", "A-A cold welds per second per kilogram of powder")
            variables["weld_probability"] = Var(("time",), "1", "fraction of particle-impacts that end in an A-A weld")
        if self.aba:
            variables["encapsulation_rate"] = Var(("time",), "s-1 kg-1",
                                                  "A-B-A encapsulations per second per kilogram of powder")
            variables["encapsulation_probability"] = Var(("time",), "1",
                                                         "fraction of particle-impacts of the soft particle "
                                                         "that encapsulate hard ones")
        return variables

    def impact(self, ctx):
        pairs = ctx.pairs
        if pairs == 0:
            return
        engine, pop = self.engine, self.engine.pop
        slots = ctx.slots[: 2 * pairs]
        hardness = pop["hardness"][slots]
        volume = pop.volume[slots]
        rad = radius(volume)
        minor, major = semi_axes(rad, pop["shape"][slots])
        exposed = pop["exposed_fraction"][slots]
        ductile = is_ductile(ctx)
        sigma = strength(ctx, pop["hardness"][ctx.slots], ductile)[: 2 * pairs]
        delta = np.broadcast_to(hertz_compliance(ctx.mix("elastic_modulus"), ctx.mix("poisson_ratio"))
                                * (np.pi if self.printed else 1.0), (len(ctx.slots),))[: 2 * pairs]
        dispersoid = np.broadcast_to(ctx.values.get("dispersoid_fraction", 0.0), (len(ctx.slots),))[: 2 * pairs]
        tan_theta = np.broadcast_to(ctx.values.get("tan_theta", 0.0), (len(ctx.slots),))[:pairs]

        first, second = np.arange(pairs), np.arange(pairs, 2 * pairs)
        a_softer = hardness[first] <= hardness[second]
        soft = np.where(a_softer, first, second)
        hard = np.where(a_softer, second, first)
        encapsulate = (self.aba & (hardness[hard] > self.ratio * hardness[soft]) & (volume[hard] < volume[soft]))
        attempt = np.where(encapsulate, True, self.aa) & ~ctx.fractured[first] & ~ctx.fractured[second]

        # A-A: contact of the smaller particle; A-B-A: the hard particle inside the soft one.
        small = np.where(volume[first] <= volume[second], first, second)
        inner = np.where(encapsulate, hard, small)
        plastic_radius = major[inner]
        if self.zone:
            mill = self.engine.scene.mill
            alpha0 = centre_approach(mill.impact_velocity, mill.ball_radius, mill.ball_density, ctx.coating_hardness)
            zone = contact_radius(alpha0 * np.asarray(ctx.values.get("approach_factor", 1.0)), mill.ball_radius)
            plastic_radius = np.minimum(plastic_radius, np.broadcast_to(zone, (len(ctx.slots),))[:pairs])
        x1 = np.where(encapsulate, exposed[soft], exposed[first])
        x2 = np.where(encapsulate, exposed[soft], exposed[second])
        weld_strength = np.where(encapsulate, sigma[soft], np.minimum(sigma[first], sigma[second]))
        pair_hardness = np.where(encapsulate, hardness[hard], 0.5 * (hardness[first] + hardness[second]))
        pair_delta = np.where(encapsulate, delta[hard], 0.5 * (delta[first] + delta[second]))
        # A-B-A: the soft metal closes over the hard particle, so both faces are the soft one's.
        covered = np.where(encapsulate, interface_dispersoid_fraction(dispersoid[soft], dispersoid[soft]),
                           interface_dispersoid_fraction(dispersoid[first], dispersoid[second]))

        area = weld_area(plastic_radius, x1, x2, covered, self.matching)
        if "validity_weld_blocked_by_dispersoids" in engine.counters:
            engine.count("validity_weld_blocked_by_dispersoids", area.clamped & attempt & (x1 * x2 > 0.0))
        holds = weld_holds(weld_force(area.value, weld_strength),
                           elastic_recovery_force(plastic_radius, pair_hardness, rad[inner], pair_delta,
                                                  covered, tan_theta, PLASTIC_COMPLIANCE_RATIO),
                           shear_force(plastic_radius, pair_hardness, tan_theta, PLASTIC_COMPLIANCE_RATIO))
        welded = np.flatnonzero(holds & attempt & (area.value > 0.0))
        if welded.size == 0:
            return
        enc = encapsulate[welded]
        one = np.where(enc, soft[welded], first[welded])
        other = np.where(enc, hard[welded], second[welded])
        engine.weld(ctx, one, other, enc)

    def record(self, engine, out, k):
        impacts = engine.tally["impacts"]
        per_kg_s = 1.0 / (engine.record_interval * engine.scene.mill.powder_charge) if k else 0.0
        if self.aa:
            out["weld_rate"][k] = engine.tally["welds"] * per_kg_s
            out["weld_probability"][k] = 2.0 * engine.tally["welds"] / impacts if impacts > 0 else 0.0
        if self.aba:
            out["encapsulation_rate"][k] = engine.tally["encapsulations"] * per_kg_s
            out["encapsulation_probability"][k] = engine.tally["encapsulations"] / impacts if impacts > 0 else 0.0
