"""The population: simulation particles held as parallel numpy arrays.

Each simulation particle (a "parcel") stands for `weight` identical real particles.  The
population size is fixed; real particle counts change through the weights:

- a fracture turns w particles of volume V into 2w of volume V/2 (weight doubles);
- a weld of parcels a and b joins k = min(w_a, w_b) real pairs: a composite parcel of
  weight k takes the lighter parcel's slot and the heavier keeps w - k.  If the weights
  are equal a slot is freed, and it is refilled by splitting the heaviest parcel in two
  halves of equal weight.

Every step is an exact bookkeeping of real particles, so powder mass per species is
conserved to rounding (docs/model.md, "Population scheme").
"""

import numpy as np


class Population:
    def __init__(self, size: int, species: int):
        self.size = size
        self.species = species
        self.arrays: dict[str, np.ndarray] = {}
        self.owners: dict[str, str] = {}

    def allocate(self, name: str, values, owner: str) -> np.ndarray:
        if name in self.arrays:
            raise ValueError(f"state {name!r} is allocated by {self.owners[name]} already")
        array = np.array(np.broadcast_to(values, (self.size, *np.shape(values)[1:])), dtype=float)
        self.arrays[name] = array
        self.owners[name] = owner
        return array

    def __getitem__(self, name: str) -> np.ndarray:
        return self.arrays[name]

    def __contains__(self, name: str) -> bool:
        return name in self.arrays

    def take(self, slots) -> dict[str, np.ndarray]:
        """Copies of every array at `slots` (a snapshot of those parcels)."""
        return {name: array[slots] for name, array in self.arrays.items()}

    def copy(self, source, target) -> None:
        for array in self.arrays.values():
            array[target] = array[source]

    # convenience views of the core state
    @property
    def weight(self) -> np.ndarray:
        return self.arrays["weight"]

    @property
    def volume(self) -> np.ndarray:
        return self.arrays["volume"]

    def parcel_volume(self) -> np.ndarray:
        """Powder volume each parcel holds, w V (m^3)."""
        return self.arrays["weight"] * self.arrays["volume"]
