"""Who meets whom in a time step: the involution i <-> (m - i) over real particles.

Each caught particle shares its collision with one partner, chosen uniformly by number of
real particles (docs/model.md 3.3, 3.5).  Simulation particle i stands for `multiplicity[i]`
units of real particles (the population's weight each); multiplicities are powers of two.
Laid out on a line of units, heaviest first (each then starts at a multiple of its size),
the involution u <-> (m - u) mod K of the units with m + 1 a multiple of the largest
multiplicity maps every particle's block onto a block of the same size, which is

- one particle of the same size: the two are a pair (or the particle is single: its block
  maps onto itself);
- a part of a heavier particle: the particle is a member of that one's group;
- a run of lighter particles: the particle leads a group, and each lighter one meets a
  piece of it the size of its own block.

Uniform multiplicities (one common weight) give the line of particles itself and m drawn
from all n: the pairing of the equal-weight scheme, unchanged.  K is padded to a multiple of
the largest multiplicity; a block whose image falls in the padding has no partner.

A pair of equal size is caught together by its first member's draw (`Pairs.key`), and its
members share their draws; a lighter member of a group is caught by its own and meets a
piece of the leader in a collision of its own (Engine._split_pieces).
"""

from dataclasses import dataclass

import numpy as np


@dataclass
class Pairs:
    """One step's pairing, in particle indices; pairs in ascending layout order of `first`."""

    first: np.ndarray  # the first member, or the heavier particle (a group's leader)
    second: np.ndarray  # its partner (a member of the leader's group where sizes differ)
    singles: np.ndarray  # particles with no partner, ascending
    leftover: np.ndarray  # per particle: units of its block without a partner (groups only)

    @property
    def key(self) -> np.ndarray:
        return self.first


def uniform_pairs(n: int, m: int) -> Pairs:
    """The equal-weight involution i <-> (m - i) mod n."""
    index = np.arange(n)
    partner = (m - index) % n
    first = np.flatnonzero(index < partner)
    return Pairs(first, partner[first], np.flatnonzero(index == partner), np.zeros(n))


def draw_m(multiplicity, n: int, stream) -> tuple[int, int]:
    """(m, padded number of units K) for this step: m + 1 a multiple of the largest block."""
    if multiplicity is None:
        return int(stream.integers(n)), n
    largest = int(multiplicity.max())
    units = int(multiplicity.sum())
    blocks = -(-units // largest)  # padded to whole blocks of the largest size
    return largest * int(stream.integers(blocks)) + largest - 1, blocks * largest


def weighted_pairs(multiplicity: np.ndarray, m: int, padded: int) -> Pairs:
    """The involution over units for powers-of-two multiplicities (see the module)."""
    n = len(multiplicity)
    size = multiplicity.astype(np.int64)
    layout = np.argsort(-size, kind="stable")  # heaviest first, then by index
    block = size[layout]
    offset = np.concatenate(([0], np.cumsum(block)))
    units = offset[-1]
    image = (m + 1 - offset[:-1] - block) % padded  # the image block starts here
    at = np.searchsorted(offset, image, "right") - 1  # layout position holding its start
    real = image < units
    at = np.where(real, at, 0)
    equal = real & (block[at] == block) & (offset[at] == image)
    lighter = real & (block[at] < block)
    # pairs of equal size, once each, led by the earlier in the layout (singles: themselves)
    position = np.arange(n)
    leads = equal & (position < at)
    lone = (equal & (position == at)) | ~real
    # groups: each lighter particle in a leader's image, in layout order
    leaders = np.flatnonzero(lighter)
    ends = np.searchsorted(offset, np.minimum(image[leaders] + block[leaders], units), "left")
    counts = ends - at[leaders]
    members = _ranges(at[leaders], counts)
    covered = np.zeros(n, dtype=np.int64)
    np.add.at(covered, np.repeat(leaders, counts), block[members])
    first = np.concatenate((position[leads], np.repeat(leaders, counts)))
    second = np.concatenate((at[leads], members))
    order = np.argsort(first, kind="stable")  # by leader's layout position
    leftover = np.zeros(n)
    leftover[layout[leaders]] = (block - covered)[leaders]
    return Pairs(
        layout[first[order]],
        layout[second[order]],
        np.sort(layout[lone]),
        leftover,
    )


def _ranges(starts, counts) -> np.ndarray:
    """The concatenated ranges starts[i], ..., starts[i] + counts[i] - 1."""
    total = int(np.sum(counts))
    begin = np.repeat(np.cumsum(counts) - counts, counts)
    return np.repeat(starts, counts) + np.arange(total) - begin
