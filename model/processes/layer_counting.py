"""Effect `lamellae`: the layered microstructure that welding builds and deformation refines."""

import numpy as np

from model.physics.geometry import semi_axes
from model.processes.base import Counter, Process, Var
from model.processes.common import largest_share, radius
from model.processes.weighted import weighted_mean

#: Layers above their bound by less than this (relative) are at it: a weld of two particles
#: whose layers were capped makes layers equal to the composite's bound but for rounding
#: (its minor axis is the sum of theirs, docs/model.md 6.2), and rounding must not decide
#: whether they count as reaching it again.
LAYER_ROUNDING = 1e-9
#: A particle whose largest species share is below this is a composite (to rounding).
PURE_SHARE = 1.0 - 1e-12
#: Share of the powder alloyed at which a scene's `alloying_time` is read.
ALLOYED_HALF = 0.5


class LayerCounting(Process):
    """Counts the layers of each particle; their mean thickness is 2 b / layers.

    A weld stacks the layers of both parents (an encapsulated layer of small particles is
    one layer); deformation thins every layer with the particle; a fracture splits the
    particle across its layers and keeps their number.  Layers cannot thin below
    `physics.interdiffusion_thickness`: there they interdiffuse, the layer count stops at
    2b / that thickness, and a composite particle's powder counts as alloyed from then on
    (docs/model.md 6.2).
    """

    state = ("layers", "alloyed")
    reads = ("volume", "shape", "composition")
    counters = {
        "validity_lamellae_interdiffused": Counter(
            "particle-impacts and welds whose layers reached the interdiffusion thickness",
            "information",
        ),
    }

    def allocate(self, engine):
        engine.pop.allocate("layers", np.ones(engine.pop.n), "lamellae")
        engine.pop.allocate("alloyed", np.zeros(engine.pop.n), "lamellae")
        self.floor = engine.scene.physics.interdiffusion_thickness

    def output_vars(self, engine):
        variables = {
            "lamella_thickness": Var(
                ("time",), "m", "volume-weighted mean thickness of welded layers (2b / layers)"
            )
        }
        if engine.species > 1:
            variables["alloyed_fraction"] = Var(
                ("time",),
                "1",
                "volume fraction of powder whose layers have thinned to the interdiffusion "
                "thickness (alloyed)",
            )
        return variables

    def impact(self, ctx):
        self._interdiffuse(ctx.slots)

    def merge(self, ctx, a, b, into, encapsulated):
        pop = self.engine.pop
        pop["layers"][into] = a["layers"] + b["layers"]
        share = b["volume"] / (a["volume"] + b["volume"])
        pop["alloyed"][into] = (1.0 - share) * a["alloyed"] + share * b["alloyed"]
        self._interdiffuse(into)

    def _interdiffuse(self, slots):
        """Layers at the interdiffusion thickness stop thinning; composites alloy."""
        pop = self.engine.pop
        minor, _ = semi_axes(radius(pop.volume[slots]), pop["shape"][slots])
        most = np.maximum(2.0 * minor / self.floor, 1.0)
        reached = pop["layers"][slots] > most * (1.0 + LAYER_ROUNDING)
        self.engine.count("validity_lamellae_interdiffused", reached)
        pop["layers"][slots] = np.minimum(pop["layers"][slots], most)
        if "composition" in pop:
            composite = largest_share(pop["composition"][slots]) < PURE_SHARE
            pop["alloyed"][slots] = np.where(reached & composite, 1.0, pop["alloyed"][slots])

    def record(self, engine, out, k):
        pop, recorded = engine.pop, engine.recorded
        held, held_total = recorded.held, recorded.held_total
        minor, _ = recorded.semi_axes
        out["lamella_thickness"][k] = weighted_mean(2.0 * minor / pop["layers"], held, held_total)
        if "alloyed_fraction" in out:
            out["alloyed_fraction"][k] = np.sum(held * pop["alloyed"]) / held_total

    def scalars(self, engine, times, out):
        if "alloyed_fraction" not in out:
            return {}
        reached = np.flatnonzero(out["alloyed_fraction"] >= ALLOYED_HALF)
        when = float(times[reached[0]]) if reached.size else float("nan")
        return {
            "alloying_time": (
                Var((), "s", "milling time at which half the powder is alloyed (NaN: never)"),
                when,
            )
        }
