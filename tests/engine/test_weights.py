"""Per-species weights (docs/model.md 3.5): a fair share of simulation particles for every
species, pairing by number of real particles, exact mass and count.

The pairing (model/engine/pairing.py) is checked against the involution it stands for,
carried out unit by unit; its partner statistics against the numbers of real particles;
the scenes against the conservation laws.
"""

from types import SimpleNamespace

import numpy as np
import pytest
from support import scenes
from support.scenes import species

from model.engine import Engine
from model.engine.engine import MAX_MULTIPLICITY, PURE, impurity_class, species_multiplicities
from model.engine.outputs import species_mass
from model.engine.pairing import draw_m, uniform_pairs, weighted_pairs
from model.engine.population import MULTIPLICITY, Population

EVERY = (
    "deformation",
    "hardening",
    "welding",
    "encapsulation",
    "fracture",
    "reoxidation",
    "dispersoids",
    "lamellae",
)


def unit_partner(u, x, largest, padded):
    """P(u) of pairing.py, unit by unit: block q of the largest size reflected to k - q, the
    offset r in it to r XOR s, for the draw x = k M + s."""
    k, s = divmod(x, largest)
    q, r = divmod(u, largest)
    return largest * ((k - q) % (padded // largest)) + (r ^ s)


def unit_pairs(multiplicity, x, padded):
    """The involution P over units, the heaviest particles first: for each particle, how
    many of its units meet each particle (the oracle weighted_pairs follows)."""
    layout = np.argsort(-multiplicity, kind="stable")
    owner = np.repeat(layout, multiplicity[layout].astype(int))
    owner = np.concatenate((owner, np.full(padded - len(owner), -1)))  # padding: nobody
    largest = int(multiplicity.max())
    meets = {}
    for u in range(len(owner)):
        v = unit_partner(u, x, largest, padded)
        assert unit_partner(v, x, largest, padded) == u  # an involution
        if owner[u] >= 0 and owner[v] >= 0 and owner[u] != owner[v]:
            key = tuple(sorted((int(owner[u]), int(owner[v]))))
            meets[key] = meets.get(key, 0) + 1
    return {key: count // 2 for key, count in meets.items()}  # each pair seen from both ends


def block_pairs(multiplicity, x, padded):
    """The same from weighted_pairs: each pair meets over the lighter member's block."""
    pairs = weighted_pairs(multiplicity, x, padded)
    met = {}
    for a, b in zip(pairs.first, pairs.second, strict=True):
        key = tuple(sorted((int(a), int(b))))
        met[key] = met.get(key, 0) + int(min(multiplicity[a], multiplicity[b]))
    return met, pairs


class Stream:
    def __init__(self, value):
        self.value = value

    def integers(self, n):
        return self.value % n


MIXTURES = {
    "two sizes": np.array([2, 1, 1, 2, 1, 2, 2, 1, 1, 1, 2], dtype=float),
    "three sizes": np.array([1, 4, 2, 1, 4, 1, 1, 2, 4, 1, 2, 1, 1], dtype=float),
    "padded": np.array([8, 1, 2, 1, 8, 1, 4], dtype=float),  # 25 units in 32
}


@pytest.mark.parametrize("name", MIXTURES)
def test_the_pairs_are_the_involution_of_real_particles(name):
    """For every draw the pairing may make, the pairs and the units they stand for are those
    of the unit-by-unit involution, and a leader's units are all met or left over."""
    multiplicity = MIXTURES[name]
    largest = int(multiplicity.max())
    _, padded = draw_m(multiplicity, len(multiplicity), Stream(0))
    for r in range(padded):
        x, padded = draw_m(multiplicity, len(multiplicity), Stream(r))
        assert x == r and padded % largest == 0 and padded >= multiplicity.sum()
        met, pairs = block_pairs(multiplicity, x, padded)
        assert met == unit_pairs(multiplicity, x, padded)
        # every particle is in one pair, or a single, or a lighter member of a group
        for particle in range(len(multiplicity)):
            in_pairs = np.count_nonzero(pairs.first == particle) + np.count_nonzero(
                pairs.second == particle
            )
            assert in_pairs + (particle in pairs.singles) >= 1
        for leader in np.unique(pairs.first):
            met_units = multiplicity[pairs.second[pairs.first == leader]].sum()
            assert met_units + pairs.leftover[leader] == multiplicity[leader]


def test_uniform_multiplicities_pair_as_the_equal_weight_scheme():
    for n in (1, 2, 7, 8, 33):
        for m in range(n):
            a, b = uniform_pairs(n, m), weighted_pairs(np.ones(n), m, n)
            np.testing.assert_array_equal(a.first, b.first)
            np.testing.assert_array_equal(a.second, b.second)
            np.testing.assert_array_equal(a.singles, b.singles)


def test_partners_are_chosen_by_number_of_real_particles():
    """Over the draws, every unit of a particle meets every unit of each other particle
    exactly once: each real particle's partner is uniform over the real particles, whatever
    the layout.  The layout here puts the labelled particles (a species, say) unevenly over
    the offsets within the blocks of the largest size, where a reflection u <-> (m - u) mod
    K (s fixed at M - 1, model 0.6.3) gave particles up to 13 % more or fewer units of
    labelled partners than their share (6 % on average)."""
    rng = np.random.default_rng(1)
    multiplicity = rng.choice([1.0, 2.0, 4.0, 8.0, 32.0], 300, p=[0.5, 0.2, 0.1, 0.1, 0.1])
    labelled = np.arange(len(multiplicity)) < 120  # by index, and so by place in the layout
    _, padded = draw_m(multiplicity, len(multiplicity), Stream(0))
    met = np.zeros((len(multiplicity), 2))  # units met with unlabelled, labelled partners
    for x in range(padded):
        pairs = weighted_pairs(multiplicity, x, padded)
        for a, b in zip(pairs.first, pairs.second, strict=True):
            units = min(multiplicity[a], multiplicity[b])
            met[a, int(labelled[b])] += units
            met[b, int(labelled[a])] += units
    own = np.where(labelled, multiplicity, 0.0), np.where(~labelled, multiplicity, 0.0)
    for label, others in ((1, own[0]), (0, own[1])):
        total = multiplicity[labelled == bool(label)].sum()
        np.testing.assert_array_equal(met[:, label], multiplicity * (total - others))


def test_equal_shares_round_each_species_weight_to_a_power_of_two():
    # real particles 1 : 3 : 100 want weights in those ratios: 1, 4 (3), 128 (100)
    np.testing.assert_array_equal(species_multiplicities([1e6, 3e6, 1e8], "equal"), [1, 4, 128])
    assert species_multiplicities([1.0, 1e6], "equal")[1] == MAX_MULTIPLICITY == 256
    np.testing.assert_array_equal(species_multiplicities([1e6, 3e6, 1e8], "number"), [1, 1, 1])


def fine_oxide(shares="equal", particles=512, time="20 min", **numerics):
    """Ni with 0.5 vol% Y2O3 of 1 um: 8 times as many oxide particles as Ni ones."""
    return scenes.scene(
        species("Ni", "25 um", 0.995),
        species("Y2O3", "2 um", 0.005),
        time=time,
        interval="5 min",
        effects=EVERY,
        particles=particles,
        seed=4,
        atmosphere="air",
        numerics={"species_shares": shares, **numerics},
    )


def test_equal_shares_give_the_coarse_species_its_share_of_particles():
    """By number the oxide would take 9 of every 10 particles; with its own weight the Ni
    keeps half (the power of two nearest to the ratio of real particles, 8)."""
    number = Engine(fine_oxide("number")).pop["composition"].sum(axis=0)
    equal = Engine(fine_oxide("equal"))
    shares = equal.pop["composition"].sum(axis=0)
    assert number[0] / number.sum() < 0.12
    assert 0.4 < shares[0] / shares.sum() < 0.6
    np.testing.assert_array_equal(np.unique(equal.pop[MULTIPLICITY]), [1.0, 8.0])


@pytest.mark.parametrize("kernel", ["numpy", "compiled"])
def test_a_weighted_scene_keeps_every_species_mass_and_the_real_count(kernel):
    """Each weld or encapsulation removes one real particle and each fracture adds one, and
    nothing else changes the count: merging within multiplicities gives nothing up.  (The
    oxide's pieces push the count over twice the target again and again here: a merge of
    three into one in odd classes once gave up more real particles than were left.)"""
    s = fine_oxide(time="40 min", kernel=kernel)
    engine = Engine(s)
    start = species_mass(engine).copy()
    ds = engine.run()
    np.testing.assert_allclose(species_mass(engine), start, rtol=1e-12)
    np.testing.assert_allclose(ds.mass.values, np.broadcast_to(start, ds.mass.shape), rtol=1e-12)
    charge = s.mill.powder_charge
    counts = ds.particles_per_kg.values * charge
    dt = np.diff(ds.time.values)
    rates = ds.fracture_rate.values - ds.weld_rate.values - ds.encapsulation_rate.values
    events = np.sum(rates[1:] * dt * charge)
    assert engine.pop.merged_away == 0.0
    assert counts[-1] - counts[0] == pytest.approx(events, rel=1e-9)
    assert ds.encapsulation_rate.values.sum() > 0  # Ni met the oxide's pieces
    # the multiplicities stay powers of two, the lightest 1
    multiplicity = engine.pop[MULTIPLICITY]
    assert multiplicity.min() == 1.0
    np.testing.assert_array_equal(2.0 ** np.round(np.log2(multiplicity)), multiplicity)


def test_merging_within_multiplicities_keeps_species_volume_and_count():
    rng = np.random.default_rng(2)
    n = 24
    pop = Population(n, 2, weight=0.5)
    pop.allocate(MULTIPLICITY, rng.choice([1.0, 2.0, 4.0], n), "test")
    pop.allocate("volume", rng.uniform(1, 2, n), "test")
    pop.allocate("composition", rng.dirichlet(np.ones(2), n), "test")
    held = pop.held_volume()[:, None] * pop["composition"]
    before, count = held.sum(axis=0), pop.real_count()
    order = np.lexsort((pop.volume, pop[MULTIPLICITY]))
    pop._merge_classes(order)
    after = (pop.held_volume()[:, None] * pop["composition"]).sum(axis=0)
    np.testing.assert_allclose(after, before, rtol=1e-14)
    assert pop.real_count() == pytest.approx(count, rel=1e-15) and pop.merged_away == 0.0
    assert pop[MULTIPLICITY].min() == 1.0


def test_an_odd_class_leaves_its_last_particle_alone():
    """Classes of 3, 5 and 1 particles (multiplicities 1, 2 and 4): 1 pair + 1 alone, 2 pairs +
    1 alone, 1 alone, so 6 particles; real count 3 + 10 + 4 = 17 units, exactly."""
    multiplicity = np.array([1.0] * 3 + [2.0] * 5 + [4.0])
    volume = np.arange(1.0, 10.0)  # ascending within each class
    pop = Population(9, 1, weight=1.0)
    pop.allocate(MULTIPLICITY, multiplicity, "test")
    pop.allocate("volume", volume, "test")
    assert pop._merge_classes(np.lexsort((pop.volume, pop[MULTIPLICITY])))
    assert pop.n == 6 and pop.real_count() == 17.0 and pop.merged_away == 0.0
    # each pair holds the mean of its two volumes at twice their multiplicity
    held = sorted(zip(pop[MULTIPLICITY].tolist(), pop.volume.tolist(), strict=True))
    assert held == [(1.0, 3.0), (2.0, 1.5), (2.0, 8.0), (4.0, 4.5), (4.0, 6.5), (4.0, 9.0)]


def test_impurity_classes_group_shares_within_a_factor_of_two():
    composition = np.array([[1.0, 0.0], [0.7, 0.3], [0.65, 0.35], [0.9, 0.1], [0.0, 1.0]])
    main = np.argmax(composition, axis=1)
    classes = impurity_class(composition, main)
    assert classes[0] == PURE and classes[4] == PURE  # each holds its main species alone
    assert classes[1] == classes[2]  # 0.3 and 0.35: both in [1/4, 1/2)
    assert classes[3] < classes[1] and classes[3] > PURE  # 0.1 lies in [1/16, 1/8)


def test_merges_do_not_spread_a_composite_over_pure_particles():
    """Pure Ni and Ni composites (a tenth oxide) alternate in volume.  Merging by volume
    alone would pair each pure particle with a composite and leave none pure, spreading the
    oxide over Ni that never met it; by impurity class, then volume, pure merges with pure
    (1 and 3, 5 and 7) and composite with composite, so the pure Ni holds what it held."""
    volume = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 0.1, 0.1])
    composite = np.array([0.9, 0.1])
    composition = np.array([[1.0, 0.0], composite] * 4 + [[0.0, 1.0]] * 2)
    pop = Population(10, 2, weight=1.0)
    pop.allocate(MULTIPLICITY, np.array([1.0] * 8 + [4.0] * 2), "test")
    pop.allocate("volume", volume, "test")
    pop.allocate("composition", composition, "test")
    orders = list(Engine._size_order(SimpleNamespace(pop=pop, species=2)))
    assert pop._merge_classes(orders[0])  # the Ni, the more numerous species, first
    pure = np.all(pop["composition"] == [1.0, 0.0], axis=1)
    mixed = np.all(pop["composition"] == composite, axis=1)
    np.testing.assert_array_equal(np.sort(pop.volume[pure]), [2.0, 6.0])  # (1+3)/2, (5+7)/2
    np.testing.assert_array_equal(np.sort(pop.volume[mixed]), [3.0, 7.0])
    # twice the multiplicity, written as the lightest 1 at twice the weight
    assert np.all(pop[MULTIPLICITY][pure | mixed] == 1.0) and pop.weight == 2.0


def test_a_merge_of_weighted_particles_takes_the_larger_members_state():
    """With multiplicities a merge keeps one member's state, not the mean: the mean strain of
    a particle near fracture and one just formed delays the one fracture and hastens the
    other's, which in Ni + 1 vol% of 1 um Y2O3 held the Ni's fractures back (docs/model.md
    3.5).  The volume is the mean and the composition its volume-weighted mean, so that
    each species' volume stays exact."""
    pop = Population(2, 2, weight=1.0)
    pop.allocate(MULTIPLICITY, np.array([1.0, 1.0]), "test")
    pop.allocate("volume", np.array([1.0, 3.0]), "test")
    pop.allocate("shape", np.array([0.2, 0.9]), "test")
    pop.allocate("hardness", np.array([1.0, 2.0]), "test")
    pop.allocate("formation_strain", np.array([0.5, 0.0]), "test")
    pop.allocate("species_strain", np.array([[0.1, 0.2], [0.3, 0.4]]), "test")
    pop.allocate("composition", np.array([[1.0, 0.0], [0.5, 0.5]]), "test")
    assert pop._merge_classes(np.array([0, 1]))
    assert pop.n == 1 and pop.weight == 2.0 and pop[MULTIPLICITY][0] == 1.0
    assert pop.volume[0] == 2.0
    assert (pop["shape"][0], pop["hardness"][0], pop["formation_strain"][0]) == (0.9, 2.0, 0.0)
    np.testing.assert_array_equal(pop["species_strain"][0], [0.3, 0.4])
    # species volumes 1 x (1, 0) + 3 x (0.5, 0.5) = (2.5, 1.5), held by 2 x 2.0
    np.testing.assert_allclose(pop["composition"][0], [0.625, 0.375], rtol=1e-15)
