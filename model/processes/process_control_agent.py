"""Effect `pca`: a process control agent, a surfactant film that keeps bared metal from welding."""

import numpy as np

from model.processes.base import Counter, Process, Var

AVOGADRO = 6.02214076e23  # 1/mol


class ProcessControlAgent(Process):
    """One film of agent over all the powder (docs/model.md 6.1).

    The agent adsorbs as a monolayer: `amount` of the powder's mass spreads over
    A0 = adsorbed_fraction amount M N_A footprint / molar_mass of surface.  The film
    spreads (liquids wet, fatty acids smear from particle to ball to particle), so it
    covers the share theta = min(1, A / S) of the powder's whole surface S.  The metal an
    impact bares is covered in proportion: the weld criterion sees x (1 - efficiency
    theta) (Section V's bared metal, Eq. 5).  New surface dilutes the film, and a share
    `consumption` of the film spread over it is lost: it decomposes on the fresh metal and
    is worked into the powder.  A weld does not bury the film for good: a weld bonds only
    where bared metal meets, and the film on the rest of the faces is exposed again when
    the particle is next flattened or fractured (docs/model.md 6.1).
    """

    reads = ("surface_area", "surface_growth")
    writes = ("pca_cover",)
    outputs = {
        "pca_coverage": Var(
            ("time",), "1", "share of the powder's surface the process control agent covers"
        ),
        "pca_remaining": Var(("time",), "1", "agent film left over the film added at t = 0"),
    }
    counters = {
        "validity_pca_spread_thin": Counter(
            "particle-impacts while the agent's film covers less than all the powder's surface",
            "information",
        ),
    }

    def allocate(self, engine):
        agent = engine.scene.pca
        self.efficiency, self.consumption = agent.efficiency, agent.consumption
        molecules = agent.amount * engine.scene.mill.powder_charge * AVOGADRO / agent.molar_mass
        self.initial = agent.adsorbed_fraction * molecules * agent.footprint
        self.film = self.initial
        self.cover = 0.0

    def _coverage(self) -> float:
        pop = self.engine.pop
        surface = pop.real_sum(pop["surface_area"])
        return min(1.0, self.film / surface) if surface > 0 else 1.0

    def impact(self, ctx):
        self.cover = self._coverage()
        ctx.values["pca_cover"] = self.efficiency * self.cover
        self.engine.count("validity_pca_spread_thin", np.full(len(ctx.slots), self.cover < 1.0))
        pop = self.engine.pop  # the real particles' new surface
        grown = pop.real_sum(np.maximum(ctx.values["surface_growth"], 0.0), ctx.slots)
        self.film = max(0.0, self.film - self.consumption * self.cover * grown)

    def record(self, engine, out, k):
        out["pca_coverage"][k] = self._coverage()
        out["pca_remaining"][k] = self.film / self.initial if self.initial > 0 else 0.0
