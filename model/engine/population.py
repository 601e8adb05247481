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

#: Arrays holding per-particle amounts (they add in a merge); every other array is
#: intensive and merges as the volume-weighted mean.
EXTENSIVE = ("volume",)


def mix(a, b, share):
    """(1 - share) a + share b, kept between a and b (rounding could step outside)."""
    mixed = (1.0 - share) * a + share * b
    return np.clip(mixed, np.minimum(a, b), np.maximum(a, b))


class Population:
    def __init__(self, size: int, species: int, weight: float):
        self.merged_away = 0.0  # real particles lost to odd merges (see _merge_neighbours)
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

    def pack(self, stagger: int = 40) -> None:
        """Move every array into one block, each `stagger` values further from a page
        boundary than the last, so that arrays read at the same index fall on different
        cache sets (the compiled kernel reads many of them together)."""
        stride = self._capacity + stagger
        sizes = [array.size // self._capacity for array in self._arrays.values()]
        block = np.zeros(stride * sum(sizes))
        at = 0
        for (name, array), size in zip(list(self._arrays.items()), sizes, strict=True):
            view = block[at : at + array.size].reshape(array.shape)
            view[...] = array
            self._arrays[name] = view
            at += stride * size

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
        """Keep n within [target/2, 2 target] by exact splitting or merging neighbours."""
        while 1 <= self.n <= target // 2:
            self.duplicate(np.arange(self.n))
            self.weight *= 0.5
        while self.n > 2 * target:
            self._merge_neighbours(order_key())

    def _merge_neighbours(self, order) -> None:
        """Merge neighbours in `order` pairwise into particles of double weight.

        With an odd count the last three merge into one particle of double weight holding
        all three volumes: mass stays exact, and the real particle count drops by one
        weight (counted in `merged_away`), the one place where the count is not exact.
        """
        if self.n % 2:
            *order, third = order
            order = np.asarray(order)
            self._absorb(order[-1], third)
            self.merged_away += self.weight
        first, second = order[0::2], order[1::2]
        self._absorb(first, second, mean=True)
        self.remove(np.concatenate((second, [third])) if self.n % 2 else second)
        self.weight *= 2.0

    def _absorb(self, into, other, mean=False) -> None:
        """Put the particles `other` into `into`: volumes added (or averaged, `mean`), species
        volumes likewise, every other state the volume-weighted mean."""
        volume = self._arrays["volume"]
        share = volume[other] / (volume[into] + volume[other])
        for name, array in self._arrays.items():
            if name in EXTENSIVE:
                total = array[into] + array[other]
                array[into] = 0.5 * total if mean else total
            else:  # composition (species volume fractions) and every intensive state
                weight = np.reshape(share, np.shape(share) + (1,) * (array.ndim - 1))
                array[into] = mix(array[into], array[other], weight)

    # --- totals ----------------------------------------------------------------------------

    def held_volume(self) -> np.ndarray:
        """Powder volume each simulation particle holds, weight x V (m^3)."""
        return self.weight * self._arrays["volume"][: self.n]
