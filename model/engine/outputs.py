"""Population statistics recorded at each output time (the outputs every scene has)."""

from functools import cached_property

import numpy as np

from model.engine.compiled import stepper
from model.engine.compiled.stepper import KeptPass, sorted_pass
from model.physics.geometry import semi_axes
from model.physics.mills.charge import ball_mass
from model.physics.mills.speeds import caught_speed_atoms, mean_square_speed_factor, reduced_mass
from model.processes.base import Var
from model.processes.common import largest_share, radius, species_totals
from model.processes.weighted import KeptSort, sums_of_products, weighted_mean

#: Fixed log-spaced diameter bins, 10 per decade from 10 nm to 10 mm, so that the size
#: distributions of all scenes of a campaign share one coordinate.
SIZE_BIN_EDGES = np.logspace(-8, -2, 61)
SIZE_BINS = len(SIZE_BIN_EDGES) - 1


def core_outputs(engine) -> dict[str, Var]:
    outputs = {
        "d10": Var(
            ("time",),
            "m",
            "volume-weighted 10th percentile diameter of the volume-equivalent sphere",
        ),
        "d50": Var(
            ("time",),
            "m",
            "volume-weighted median diameter of the volume-equivalent sphere (2 R_p)",
        ),
        "d90": Var(
            ("time",),
            "m",
            "volume-weighted 90th percentile diameter of the volume-equivalent sphere",
        ),
        "flake_diameter_d50": Var(
            ("time",),
            "m",
            "volume-weighted median flake diameter 2c (laser diffraction, microscopy)",
        ),
        "flake_thickness_d50": Var(("time",), "m", "volume-weighted median flake thickness 2b"),
        "hardness_mean": Var(("time",), "Pa", "volume-weighted mean Vickers hardness"),
        "hardness_p10": Var(("time",), "Pa", "volume-weighted 10th percentile hardness"),
        "hardness_p50": Var(("time",), "Pa", "volume-weighted median hardness"),
        "hardness_p90": Var(("time",), "Pa", "volume-weighted 90th percentile hardness"),
        "shape_factor_mean": Var(("time",), "1", "volume-weighted mean shape factor b/c"),
        "particles_per_kg": Var(("time",), "kg-1", "real particles per kilogram of powder"),
        "mass": Var(("time", "species"), "kg", "powder mass of each species (conserved)"),
        "size_distribution": Var(
            ("time", "size_bin"), "1", "volume fraction of powder in each size bin"
        ),
        "size_fraction_below_bins": Var(
            ("time",), "1", "volume fraction of powder finer than the smallest size bin"
        ),
        "size_fraction_above_bins": Var(
            ("time",), "1", "volume fraction of powder coarser than the largest size bin"
        ),
        "impacts_per_particle": Var(("time",), "1", "expected impacts per particle since t = 0"),
        "impact_interval": Var(("time",), "s", "mean time between impacts of a given particle"),
    }
    if engine.species > 1:
        outputs["composite_fraction"] = Var(
            ("time",), "1", "volume fraction of powder in particles of two or more species"
        )
        outputs["species_d50"] = Var(
            ("time", "species"),
            "m",
            "median diameter of the particles holding each species, weighted by its volume",
        )
    return outputs


#: The mill's quantities every scene reports (constants of the scene: no time dimension).
MILL_OUTPUTS = {
    "ball_count": Var((), "1", "number of balls in the mill"),
    "ball_to_powder_ratio": Var((), "1", "mass of the balls over the mass of the powder"),
    "collision_frequency": Var((), "s-1", "impacts per second in the whole mill"),
    "impact_velocity_mean": Var(
        (), "m s-1", "mean relative velocity of ball and ball (or wall) at impact"
    ),
    "impact_energy_mean": Var(
        (), "J", "mean kinetic energy of the relative motion at impact, mu <v^2> / 2"
    ),
    "coating_thickness": Var((), "m", "powder coating thickness on a ball (Eq. 4, h0)"),
}
#: The mill field each reports (the mill's resolved value).
_MILL_FIELD = {"impact_velocity_mean": "impact_velocity", "impact_energy_mean": "impact_velocity"}


def mill_outputs(scene) -> dict[str, tuple[Var, float, str]]:
    """name -> (variable, value, how it was obtained: 'derived' or 'given')."""
    mill = scene.mill
    values = {name: float(mill[_MILL_FIELD.get(name, name)]) for name in MILL_OUTPUTS}
    atoms = caught_speed_atoms(mill)
    mass = reduced_mass(mill, ball_mass(mill.ball_radius, mill.ball_density))
    mean_square = mill.impact_velocity**2 * mean_square_speed_factor(atoms)
    values["impact_energy_mean"] = 0.5 * mass * mean_square
    return {
        name: (
            var,
            values[name],
            "derived" if _MILL_FIELD.get(name, name) in scene.derived else "given",
        )
        for name, var in MILL_OUTPUTS.items()
    }


#: Band about the final d50 that defines the steady state (steady_state_time).
STEADY_BAND = 0.05
STEADY_STATE = Var(
    (),
    "s",
    "milling time after which d50 stays within 5 % of its final value (the final time if it "
    "enters the band only there)",
)


def steady_state_time(times: np.ndarray, d50: np.ndarray) -> float:
    """The earliest output time from which every later d50 lies within STEADY_BAND of the
    last.  A scene that settles only at its last record reports its milling time: read a
    value near the end of the run as "not yet steady"."""
    band = STEADY_BAND * abs(d50[-1]) * (1 + 1e-12)  # closed: 5 % exactly is inside
    outside = np.flatnonzero(np.abs(d50 - d50[-1]) > band)
    return float(times[0] if outside.size == 0 else times[min(outside[-1] + 1, len(times) - 1)])


def species_mass(engine, recorded=None) -> np.ndarray:
    """Powder mass of each species (kg), summed over the simulation particles (`recorded`:
    the record's Recorded, whose held volumes and their sum it reuses)."""
    pop = engine.pop
    recorded = Recorded(engine) if recorded is None else recorded
    if "composition" in pop:
        volume = species_totals(pop["composition"] * recorded.held[:, None])
    else:
        volume = np.array([recorded.held_total])
    return volume * engine.props["density"]


class Recorded:
    """The population's quantities that several records read at one output time, each
    computed once, when first read, by the operations each record made for itself, or by
    record.c's passes, which give the same bits (tests/engine/test_record_arithmetic.py).
    Engine._record makes one per output time (`engine.recorded`): a record must not change
    the population it describes."""

    #: The arrays whose held-volume-weighted means `mean` takes (their sums in one pass).
    MEANS = ("hardness", "shape")

    def __init__(self, engine, compiled=True):
        self.engine, self.pop = engine, engine.pop
        self.compiled = compiled  # False: numpy alone (the tests' reference)

    @cached_property
    def held(self) -> np.ndarray:
        """Powder volume each simulation particle holds (Population.held_volume)."""
        return self.pop.held_volume()

    @cached_property
    def _sums(self) -> np.ndarray:
        """The sums over the particles the records take, in one pass: np.sum(held),
        np.sum(held * x) for each x of MEANS, then Engine.coating_hardness's two."""
        coating = self.engine.coating_weights()
        pairs = [(self.held, None), *((self.held, self.pop[name]) for name in self.MEANS)]
        pairs += [(coating, self.pop["hardness"]), (coating, None)]
        return sums_of_products(pairs, stepper.sums_of_products if self.compiled else None)

    @property
    def held_total(self):
        return self._sums[0]

    def mean(self, name) -> float:
        """The held-volume-weighted mean of the population's array `name` (of MEANS)."""
        weighted = self._sums[1 + self.MEANS.index(name)]
        return weighted_mean(self.pop[name], self.held, self.held_total, weighted)

    @property
    def coating_hardness(self) -> float:
        """Engine.coating_hardness, from these sums."""
        return float(self._sums[-2] / self._sums[-1])

    @cached_property
    def radius(self) -> np.ndarray:
        """Volume-equivalent radius R_p of each particle."""
        return radius(self.pop.volume)

    @cached_property
    def semi_axes(self) -> tuple[np.ndarray, np.ndarray]:
        """Each particle's minor and major semi-axes (b, c; Eq. 18)."""
        return semi_axes(self.radius, self.pop["shape"])


#: The quantities each record sorts, each sort kept from record to record.
SORTED = ("diameter", "flake_diameter", "flake_thickness", "hardness")


class RecordSorts:
    """An engine's record sorts (KeptSort: each costs what changed since the last record),
    and its particle-impacts at the last record: where they reached KeptPass.MOST_CHANGED
    of the particles since, most values changed, and each sort is taken in full without
    trying its kept order (a hint only: the results are the same either way)."""

    def __init__(self):
        self.sorts = {name: KeptSort(sorted_pass, KeptPass()) for name in SORTED}
        self._impacts = None

    def few_changed(self, engine) -> bool:
        impacts, self._impacts = self._impacts, engine.particle_impacts
        if impacts is None:
            return False
        return engine.particle_impacts - impacts <= KeptPass.MOST_CHANGED * engine.pop.n


def record_core(engine, out, k) -> None:
    pop, sorts, recorded = engine.pop, engine.record_sorts.sorts, engine.recorded
    few = engine.record_sorts.few_changed(engine)
    held, held_total = recorded.held, recorded.held_total
    diameter = 2.0 * recorded.radius
    sizes = sorts["diameter"](diameter, held, few)  # one sort: size quantiles and distribution
    out["d10"][k], out["d50"][k], out["d90"][k] = sizes.quantiles((0.1, 0.5, 0.9))
    minor, major = recorded.semi_axes
    flakes = sorts["flake_diameter"](2.0 * major, held, few)
    out["flake_diameter_d50"][k] = flakes.quantiles((0.5,))[0]
    flakes = sorts["flake_thickness"](2.0 * minor, held, few)
    out["flake_thickness_d50"][k] = flakes.quantiles((0.5,))[0]
    out["hardness_mean"][k] = recorded.mean("hardness")
    out["hardness_p10"][k], out["hardness_p50"][k], out["hardness_p90"][k] = sorts["hardness"](
        pop["hardness"], held, few
    ).quantiles((0.1, 0.5, 0.9))
    out["shape_factor_mean"][k] = recorded.mean("shape")
    out["particles_per_kg"][k] = pop.real_count() / engine.scene.mill.powder_charge
    out["mass"][k] = species_mass(engine, recorded)
    # Every particle is counted: those outside the bins in the two overflow fractions.
    histogram, below, above = sizes.histogram(SIZE_BIN_EDGES)
    total = sizes.cumulative[-1]
    out["size_distribution"][k] = histogram / total
    out["size_fraction_below_bins"][k] = below / total
    out["size_fraction_above_bins"][k] = above / total
    out["impacts_per_particle"][k] = engine.impacts_per_particle
    out["impact_interval"][k] = 1.0 / engine.catch_rate(recorded.coating_hardness)
    if engine.species > 1:
        composition = pop["composition"]
        mixed = largest_share(composition) < 1.0 - 1e-12
        out["composite_fraction"][k] = np.sum(held[mixed]) / held_total
        for s in range(engine.species):  # the diameters' one sort serves each species too
            out["species_d50"][k, s] = sizes.quantiles_by(held * composition[:, s], [0.5])[0]


def coordinates(engine, times) -> dict:
    centres = np.sqrt(SIZE_BIN_EDGES[:-1] * SIZE_BIN_EDGES[1:])
    return {
        "time": (
            "time",
            times,
            {"units": "s", "long_name": "milling time", "standard_name": "time"},
        ),
        "species": ("species", list(engine.scene.species), {"long_name": "powder species"}),
        "size_bin": (
            "size_bin",
            centres,
            {"units": "m", "long_name": "particle diameter (bin centre)"},
        ),
        "size_bin_lower": (
            "size_bin",
            SIZE_BIN_EDGES[:-1],
            {"units": "m", "long_name": "lower bin edge"},
        ),
        "size_bin_upper": (
            "size_bin",
            SIZE_BIN_EDGES[1:],
            {"units": "m", "long_name": "upper bin edge"},
        ),
    }
