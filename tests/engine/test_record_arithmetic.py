"""The records' arithmetic in C (model/engine/compiled/record.c) against the numpy statements
it stands for, bit for bit: numpy's sums (its pairwise summation), the midpoint rule's
abscissae, and the quantities outputs.Recorded shares between the records."""

import numpy as np
import pytest

from model.engine import Engine
from model.engine.compiled import stepper
from model.engine.compiled.stepper import library, sorted_pass
from model.engine.outputs import SIZE_BIN_EDGES, Recorded
from model.physics.geometry import semi_axes
from model.physics.mills import shaker
from model.physics.mills.speeds import _weighted_atoms, caught_speed_atoms
from model.processes.common import radius
from model.processes.weighted import Sorted, midpoints, sums_of_products
from tests.support.scenes import CU, CU_NB, NI_Y2O3, scene

compiled = pytest.mark.skipif(library() is None, reason="no C compiler: numpy's arithmetic only")

#: Lengths about every boundary of numpy's pairwise sum: under 8 (a plain loop), blocks of
#: up to 128 (eight running sums and a remainder), halves cut to multiples of 8 above.
LENGTHS = (
    *range(0, 140),
    255,
    256,
    257,
    1000,
    4095,
    4096,
    4097,
    8191,
    8192,
    8193,
    20001,
    65537,
    131072,
)


def _bits(values) -> np.ndarray:
    return np.asarray(values, dtype=np.float64).view(np.uint64)


def _arrays(rng, n):
    """Values of both signs over twenty orders of magnitude: sums whose last bits depend on
    the order of every addition (a reassociated or fused sum would differ)."""
    return [rng.normal(size=n) * 10.0 ** rng.uniform(-10, 10, n) for _ in range(3)]


@compiled
def test_the_compiled_sums_are_numpys_to_the_bit():
    rng = np.random.default_rng(21)
    for n in LENGTHS:
        a, b, c = _arrays(rng, n)
        pairs = [(a, None), (a, b), (c, b), (b, None)]
        got = stepper.sums_of_products(pairs)
        want = [np.sum(a), np.sum(a * b), np.sum(c * b), np.sum(b)]  # the oracle: numpy
        np.testing.assert_array_equal(_bits(got), _bits(want), err_msg=f"n = {n}")
        np.testing.assert_array_equal(_bits(sums_of_products(pairs)), _bits(want))


@compiled
@np.errstate(invalid="ignore", over="ignore")
def test_the_compiled_sums_keep_numpys_special_values():
    for a in ([-0.0, -0.0], [-0.0] * 9, [1.0, np.inf], [np.inf, -np.inf, 1.0], [1e308] * 200):
        a = np.array(a)
        got = stepper.sums_of_products([(a, None), (a, a)])
        want = [np.sum(a), np.sum(a * a)]
        np.testing.assert_array_equal(_bits(got), _bits(want), err_msg=str(a))
    assert np.isnan(stepper.sums_of_products([(np.array([1.0, np.nan]), None)])[0])


def test_arrays_the_compiled_sums_cannot_take_are_left_to_numpy():
    a = np.arange(10.0)
    assert stepper.sums_of_products([(a[::2], None)]) is None  # not contiguous
    assert stepper.sums_of_products([(a, np.arange(10))]) is None  # not doubles
    assert stepper.sums_of_products([(a, a[:5])]) is None  # unequal lengths
    assert sums_of_products([(a[::2], a[1::2])], stepper.sums_of_products) == np.sum(
        a[::2] * a[1::2]
    )


@compiled
@pytest.mark.parametrize("weights", ["uniform", "spread", "some_zero", "one_weight"])
def test_the_compiled_midpoints_are_numpys_to_the_bit(weights):
    rng = np.random.default_rng(22)
    for n in (1, 2, 7, 100, 4096, 5000):
        values = rng.uniform(1e-6, 1e-4, n)
        w = {
            "uniform": rng.uniform(0.5, 2.0, n),
            "spread": 10.0 ** rng.uniform(-12, 0, n),
            "some_zero": np.where(rng.uniform(size=n) < 0.3, 0.0, rng.uniform(size=n)),
            "one_weight": np.full(n, 0.1),
        }[weights]
        if not np.any(w > 0.0):
            w[0] = 1.0
        sorted_ = Sorted(values, w, sorted_pass)
        assert sorted_._midpoints is not None  # the compiled pass gave them
        want = (sorted_.cumulative - 0.5 * sorted_.weights) / sorted_.cumulative[-1]
        np.testing.assert_array_equal(_bits(sorted_.midpoints), _bits(want))
        numpy_sorted = Sorted(values, w)
        np.testing.assert_array_equal(_bits(numpy_sorted.midpoints), _bits(want))
        quantiles = [0.0, 0.1, 0.5, 0.9, 1.0]
        np.testing.assert_array_equal(
            sorted_.quantiles(quantiles), np.interp(quantiles, want, sorted_.values)
        )


def test_a_sorts_answers_are_given_again_as_copies():
    rng = np.random.default_rng(23)
    values, weights = rng.uniform(1e-6, 1e-3, 500), rng.uniform(1.0, 2.0, 500)
    sorted_ = Sorted(values, weights)
    first = sorted_.quantiles([0.1, 0.5, 0.9])
    first[:] = -1.0  # a caller's change must not reach the next answer
    expected = np.interp(
        [0.1, 0.5, 0.9], midpoints(sorted_.weights, sorted_.cumulative), values[sorted_.order]
    )
    np.testing.assert_array_equal(sorted_.quantiles((0.1, 0.5, 0.9)), expected)
    histogram, below, above = sorted_.histogram(SIZE_BIN_EDGES)
    expected_histogram, _ = np.histogram(values, bins=SIZE_BIN_EDGES, weights=weights)
    histogram[:] = 0.0
    again, below_again, above_again = sorted_.histogram(SIZE_BIN_EDGES)
    np.testing.assert_allclose(again, expected_histogram, rtol=1e-12)
    assert (below_again, above_again) == (below, above)


EVENTS = ("deformation", "hardening", "welding", "fracture")


def _engines():
    """Engines partway through scenes of one species, of two (lamellae: alloyed fraction),
    and of species weights of their own (multiplicities)."""
    cases = (
        scene(CU, time="20 min", effects=EVENTS),
        scene(*CU_NB, time="20 min", effects=(*EVENTS, "lamellae"), particles=256),
        scene(*NI_Y2O3, time="10 min", particles=256, numerics={"species_shares": "equal"}),
    )
    for case in cases:
        engine = Engine(case)
        engine.run()
        yield engine


@pytest.mark.parametrize("compiled_sums", [True, False])
def test_recorded_gives_what_each_record_computed_for_itself(compiled_sums):
    for engine in _engines():
        pop = engine.pop
        recorded = Recorded(engine, compiled=compiled_sums)
        held = pop.held_volume()
        np.testing.assert_array_equal(recorded.held, held)
        assert _bits(recorded.held_total) == _bits(np.sum(held))
        for name in Recorded.MEANS:
            values = pop[name]
            mean = min(max(np.sum(held * values) / np.sum(held), values.min()), values.max())
            assert _bits(recorded.mean(name)) == _bits(mean), name
        assert _bits(recorded.coating_hardness) == _bits(engine.coating_hardness())
        # the records took semi_axes of half of twice the radius: the same numbers
        minor, major = semi_axes(2.0 * radius(pop.volume) / 2.0, pop["shape"])
        np.testing.assert_array_equal(recorded.semi_axes[0], minor)
        np.testing.assert_array_equal(recorded.semi_axes[1], major)


def test_the_shakers_speed_atoms_are_computed_once_and_read_only():
    mill = scene(CU, time="1 min", base_mill={}, mill={"preset": "spex-8000"}).mill
    atoms = caught_speed_atoms(mill)
    assert caught_speed_atoms(mill) is atoms and not atoms.flags.writeable
    ratio = shaker.gap_ratio(mill.vial_length, mill.ball_radius, mill.stroke)
    speeds = shaker.impacts(round(ratio, 12), mill.restitution).speeds
    np.testing.assert_array_equal(atoms, _weighted_atoms(speeds / speeds.mean()))
