"""Effect `hardening`: each species hardens by its own law (Eq. 3 or a saturating law)."""

import numpy as np

from model.physics.hardening import capped_hardness, refined_crystallite_size
from model.processes.base import Process, Var
from model.processes.common import species_totals


class WorkHardening(Process):
    """Accumulated strain per species and the particle hardness that follows from it.

    All species in a particle take the impact's strain (they co-deform); a particle's
    hardness is the volume-weighted mean of its species' hardnesses (rule of mixtures).
    Every law is capped at the media hardness (counted by `deformation`).
    """

    state = ("species_strain",)
    reads = ("strain", "composition", "volume")
    writes = ("hardness",)
    #: a species' own hardness where it holds no powder (record); its crystallites' law
    properties = (
        "hardness",
        "crystallite_size",
        "steady_crystallite_size",
        "refinement_strain",
    )

    def allocate(self, engine):
        engine.pop.allocate("species_strain", np.zeros((engine.pop.n, engine.species)), "hardening")
        self.media = engine.scene.mill.media_hardness
        self.laws = [(s.hardness_law, dict(s)) for s in engine.scene.powder]

    def species_hardness(self, strain) -> np.ndarray:
        """Hardness of each species at `strain` (rows: particles, columns: species)."""
        return np.stack(
            [
                capped_hardness(law, strain[:, s], self.media, **params).value
                for s, (law, params) in enumerate(self.laws)
            ],
            axis=1,
        )

    def particle_hardness(self, strain, composition):
        by_species = self.species_hardness(strain)
        if composition is None:
            return by_species[:, 0]
        return np.sum(composition * by_species, axis=1)

    def impact(self, ctx):
        pop, slots = self.engine.pop, ctx.slots
        strain = pop["species_strain"][slots] + ctx.values["strain"][:, None]
        pop["species_strain"][slots] = strain
        pop["hardness"][slots] = self.particle_hardness(strain, ctx.composition)

    def merge(self, ctx, a, b, into, encapsulated):
        pop = self.engine.pop
        if "composition" in pop:
            held_a = a["volume"][:, None] * a["composition"]
            held_b = b["volume"][:, None] * b["composition"]
        else:
            held_a = a["volume"][:, None]
            held_b = b["volume"][:, None]
        held = held_a + held_b
        mixed = held_a * a["species_strain"] + held_b * b["species_strain"]
        strain = np.divide(mixed, held, out=np.zeros_like(mixed), where=held > 0.0)
        pop["species_strain"][into] = strain
        composition = pop["composition"][into] if "composition" in pop else None
        pop["hardness"][into] = self.particle_hardness(strain, composition)

    def species_crystallites(self, strain) -> np.ndarray:
        """Crystallite size of each species at `strain` (docs/model.md 6.3), one species
        at a time: broadcast over the short species axis, numpy's loops cost twice as much
        (the same operations on the same values: the same bits)."""
        props = self.engine.props
        return np.stack(
            [
                refined_crystallite_size(
                    strain[:, s],
                    props["crystallite_size"][s],
                    props["steady_crystallite_size"][s],
                    props["refinement_strain"][s],
                )
                for s in range(strain.shape[1])
            ],
            axis=1,
        )

    def output_vars(self, engine):
        variables = {
            "crystallite_size": Var(
                ("time",),
                "m",
                "volume-weighted mean crystallite size (compare XRD line broadening)",
            )
        }
        if engine.species < 2:
            return variables
        return {
            **variables,
            "species_hardness_mean": Var(
                ("time", "species"), "Pa", "volume-weighted mean hardness of each species"
            ),
            "species_crystallite_size": Var(
                ("time", "species"), "m", "volume-weighted mean crystallite size of each species"
            ),
        }

    def record(self, engine, out, k):
        pop = engine.pop
        held = engine.recorded.held[:, None]
        if "composition" in pop:
            held = held * pop["composition"]
        strain = pop["species_strain"]
        crystallites = self.species_crystallites(strain)
        out["crystallite_size"][k] = np.sum(held * crystallites) / np.sum(held)
        if engine.species < 2:
            return
        total = species_totals(held)
        for name, values, empty in (
            ("species_hardness_mean", self.species_hardness(strain), engine.props["hardness"]),
            ("species_crystallite_size", crystallites, engine.props["crystallite_size"]),
        ):
            out[name][k] = np.divide(
                species_totals(held * values), total, out=empty.copy(), where=total > 0
            )
