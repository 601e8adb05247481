"""The population: simulation particles held as parallel numpy arrays.

Every simulation particle stands for `weight` identical real particles, times its
`multiplicity` where the species have weights of their own (a power of two per particle,
the lightest 1; docs/model.md 3.5).  Pairing follows real particles by number
(model/engine/pairing.py), and welds and fractures are exact:

- a fracture turns one simulation particle into two, each with half the volume;
- a weld turns two of one multiplicity into one holding both volumes (and species
  volumes); a heavier particle meets lighter ones through pieces of itself, split off in
  their collisions (Engine._split_pieces).

The number of simulation particles `n` therefore drifts; `rescale` keeps it between
target/2 and 2 target (docs/model.md, "Population scheme"):

- below target/2 every particle is split into two of half the weight (exact);
- above 2 target, neighbours in (main species, multiplicity, impurity class, size) are
  merged in pairs into one of double the weight (or multiplicity): the mean volume and
  species volumes (so powder mass per species and the real particle count stay exact), and
  the larger member's every other state (a mean of two states biased the welds and
  fractures).  The mean volume smooths the distribution at the spacing of neighbours, a
  bias that falls as the population grows.
"""

import numpy as np

#: Arrays holding per-particle amounts (they add in a merge); every other array is
#: intensive, and a merge keeps the larger member's (Population._absorb).
EXTENSIVE = ("volume",)
MULTIPLICITY = "multiplicity"
#: Species volume fractions: a merge keeps the species volumes, so their mean by volume.
COMPOSITION = "composition"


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
            grown[: self.n] = array[: self.n]  # only the live particles: memory others never touch
            self._arrays[name] = grown

    def pack(self, stagger: int = 40) -> None:
        """Move every array into one block, each `stagger` values further from a page
        boundary than the last, so that arrays read at the same index fall on different
        cache sets (the compiled kernel reads many of them together).  Only the live
        particles are copied: the rest of the block stays unwritten (and unpaged)."""
        stride = self._capacity + stagger
        sizes = [array.size // self._capacity for array in self._arrays.values()]
        block = np.zeros(stride * sum(sizes))
        at = 0
        for (name, array), size in zip(list(self._arrays.items()), sizes, strict=True):
            view = block[at : at + array.size].reshape(array.shape)
            view[: self.n] = array[: self.n]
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
            if MULTIPLICITY not in self._arrays:
                self._merge_neighbours(order_key())
            elif not any(self._merge_classes(order) for order in order_key()):
                return  # every class holds one particle: nothing to merge

    def _merge_classes(self, order) -> bool:
        """_merge_neighbours within each multiplicity (a run of `order`): merged pairs take
        twice the multiplicity, the common weight stays.  The last particle of an odd class
        is left alone, as is a class of one: it keeps its multiplicity, so that the real
        count stays exact (a three-into-one merge gave up a multiplicity each time, and with
        a class per multiplicity and species that added up; docs/model.md 3.5).  False where
        every class holds one particle."""
        multiplicity = self._arrays[MULTIPLICITY]
        classes = multiplicity[order]
        starts = np.flatnonzero(np.concatenate(([True], classes[1:] != classes[:-1])))
        first, second = [], []
        for start, end in zip(starts, np.append(starts[1:], len(order)), strict=True):
            run = order[start : start + (end - start) // 2 * 2]
            first.append(run[0::2])
            second.append(run[1::2])
        first, second = np.concatenate(first), np.concatenate(second)
        if not len(first):
            return False
        self._absorb(first, second, mean=True)
        multiplicity[first] *= 2.0
        self.remove(second)
        self.normalise()
        return True

    def normalise(self) -> None:
        """The lightest multiplicity 1: the rest and the weight rescaled by powers of two."""
        lightest = float(np.min(self[MULTIPLICITY]))
        if lightest != 1.0:
            self[MULTIPLICITY][...] /= lightest
            self.weight *= lightest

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
        volumes likewise (so the composition is the volume-weighted mean), and every other
        state the larger member's.  A state is one particle's: the mean shape of a flake and
        a nearly round particle describes neither, the mean strain of a particle near
        fracture and one just formed delays the one fracture more than it hastens the
        other, and both biased the welds and fractures where merges are frequent
        (docs/model.md 3.5).  Neighbours in volume differ little in size, so which of them
        lends its state is nearly a coin toss."""
        volume = self._arrays["volume"]
        share = volume[other] / (volume[into] + volume[other])
        larger = volume[other] > volume[into]
        for name, array in self._arrays.items():
            if name in EXTENSIVE:
                total = array[into] + array[other]
                array[into] = 0.5 * total if mean else total
            elif name != COMPOSITION:
                chosen = np.reshape(larger, np.shape(larger) + (1,) * (array.ndim - 1))
                array[into] = np.where(chosen, array[other], array[into])
            else:  # the composition: species volumes kept
                weight = np.reshape(share, np.shape(share) + (1,) * (array.ndim - 1))
                array[into] = mix(array[into], array[other], weight)

    # --- totals ----------------------------------------------------------------------------

    def real(self, slots=slice(None)) -> np.ndarray:
        """Real particles each simulation particle at `slots` stands for."""
        if MULTIPLICITY in self._arrays:
            return self.weight * self[MULTIPLICITY][slots]
        return np.full(np.shape(self["volume"][slots]), self.weight)

    def real_total(self, slots) -> float:
        """Real particles the simulation particles at `slots` stand for, together (exactly:
        the common weight times a sum of whole numbers)."""
        if MULTIPLICITY in self._arrays:
            return self.weight * float(np.sum(self[MULTIPLICITY][slots]))
        return self.weight * len(slots)

    def real_sum(self, values, slots=slice(None)) -> float:
        """Sum over the real particles of `values`, one per simulation particle at `slots`."""
        if MULTIPLICITY in self._arrays:
            values = self[MULTIPLICITY][slots] * values
        return self.weight * float(np.sum(values))

    def real_count(self) -> float:
        """Real particles in all."""
        if MULTIPLICITY in self._arrays:
            return self.weight * float(np.sum(self[MULTIPLICITY]))
        return self.weight * self.n

    def held_volume(self) -> np.ndarray:
        """Powder volume each simulation particle holds, weight x multiplicity x V (m^3)."""
        if MULTIPLICITY in self._arrays:
            return self.weight * self[MULTIPLICITY] * self["volume"]
        return self.weight * self._arrays["volume"][: self.n]
