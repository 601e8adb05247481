"""The population: simulation particles of equal weight, held as parallel numpy arrays.

Every simulation particle stands for the same number `weight` of identical real
particles, so pairing particles uniformly pairs real particles uniformly (number-correct
kinetics), and welds and fractures are exact:

- a fracture turns one simulation particle into two, each with half the volume;
- a weld turns two into one holding both volumes (and species volumes).

The number of simulation particles `n` therefore drifts; `rescale` keeps it between
target/2 and 2 target (docs/model.md, "Population scheme"):

- below target/2 every particle is split into two of half the weight (exact);
- above 2 target, neighbours in (main species, size) are merged in pairs into one of
  double the weight carrying their mean particle: the mean volume and species volumes
  (so powder mass per species and the real particle count stay exact) and the
  volume-weighted mean of every other state.  This smooths the distribution at the
  spacing of neighbours, a bias that falls as the population grows.
"""

import numpy as np

#: Arrays whose merged value is the plain mean (per-particle amounts, equal weights);
#: every other array is intensive and merges as the volume-weighted mean.
EXTENSIVE = ("volume",)


class Population:
    def __init__(self, size: int, species: int, weight: float):
        self.n = size
        self.species = species
        self.weight = weight
        self._capacity = max(2 * size, 4)
        self._arrays: dict[str, np.ndarray] = {}
        self.owners: dict[str, str] = {}

    # --- storage -------------------------------------------------------------------------

    def allocate(self, name: str, values, owner: str) -> np.ndarray:
        if name in self._arrays:
            raise ValueError(f"state {name!r} is allocated by {self.owners[name]} already")
        values = np.asarray(values, dtype=float)
        tail = values.shape[1:] if values.ndim > 1 else ()
        array = np.zeros((self._capacity, *tail))
        array[: self.n] = values if values.ndim else np.full(self.n, values)
        self._arrays[name] = array
        self.owners[name] = owner
        return array[: self.n]

    def __getitem__(self, name: str) -> np.ndarray:
        """The live particles' values (a view: writing to it writes the state)."""
        return self._arrays[name][: self.n]

    def __contains__(self, name: str) -> bool:
        return name in self._arrays

    @property
    def names(self):
        return tuple(self._arrays)

    @property
    def volume(self) -> np.ndarray:
        return self["volume"]

    def take(self, slots) -> dict[str, np.ndarray]:
        """Copies of every array at `slots` (a snapshot of those particles)."""
        return {name: array[slots] for name, array in self._arrays.items()}

    def _reserve(self, n: int) -> None:
        if n <= self._capacity:
            return
        while self._capacity < n:
            self._capacity *= 2
        for name, array in self._arrays.items():
            grown = np.zeros((self._capacity, *array.shape[1:]))
            grown[: len(array)] = array
            self._arrays[name] = grown

    # --- changes of the particle count ----------------------------------------------------

    def duplicate(self, slots) -> np.ndarray:
        """Append copies of the particles at `slots`; return the new slots."""
        slots = np.asarray(slots)
        new = np.arange(self.n, self.n + len(slots))
        self._reserve(self.n + len(slots))
        for array in self._arrays.values():
            array[new] = array[slots]
        self.n += len(slots)
        return new

    def remove(self, slots) -> None:
        """Drop the particles at `slots` (distinct), filling the holes with particles from the end."""
        slots = np.asarray(slots, dtype=int)
        if slots.size == 0:
            return
        keep_n = self.n - slots.size
        alive = np.ones(self.n, dtype=bool)
        alive[slots] = False
        holes = np.flatnonzero(~alive[:keep_n])
        tail = keep_n + np.flatnonzero(alive[keep_n:])
        for array in self._arrays.values():
            array[holes] = array[tail]
        self.n = keep_n

    def rescale(self, target: int, order_key) -> None:
        """Keep n within [target/2, 2 target] by exact splitting or pairwise merging."""
        if self.n <= target // 2 and self.n >= 1:
            self.duplicate(np.arange(self.n))
            self.weight *= 0.5
        elif self.n > 2 * target and self.n % 2 == 0:
            self._merge_neighbours(order_key())

    def _merge_neighbours(self, order) -> None:
        first, second = order[0::2], order[1::2]
        volume = self._arrays["volume"]
        held_1, held_2 = volume[first], volume[second]
        share = held_2 / (held_1 + held_2)
        for name, array in self._arrays.items():
            if name in EXTENSIVE:
                array[first] = 0.5 * (array[first] + array[second])
            elif name == "composition":  # species volumes per particle, as fractions
                array[first] = (1.0 - share)[:, None] * array[first] + share[:, None] * array[second]
            else:
                weight = share.reshape((-1,) + (1,) * (array.ndim - 1))
                array[first] = (1.0 - weight) * array[first] + weight * array[second]
        self.remove(second)
        self.weight *= 2.0

    # --- totals ----------------------------------------------------------------------------

    def parcel_volume(self) -> np.ndarray:
        """Powder volume each simulation particle holds, weight x V (m^3)."""
        return self.weight * self._arrays["volume"][: self.n]
