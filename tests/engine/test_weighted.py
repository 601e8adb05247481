"""Weighted statistics of the population (model/processes/weighted.py): quantiles and the
size histogram from one sort, against values worked out by hand and against numpy."""

import numpy as np
import pytest

from model.engine.compiled.stepper import library, sorted_pass
from model.processes.weighted import (
    TIE,
    Sorted,
    _numpy_pass,
    midpoints,
    weighted_mean,
    weighted_quantiles,
)


def test_midpoint_quantiles_by_hand():
    # weights 1, 2, 1 at 10, 20, 30: midpoints 0.125, 0.5, 0.875 of the total 4
    values, weights = np.array([30.0, 10.0, 20.0]), np.array([1.0, 1.0, 2.0])
    np.testing.assert_allclose(
        weighted_quantiles(values, weights, [0.125, 0.5, 0.6875, 0.9]), [10.0, 20.0, 25.0, 30.0]
    )


def test_tied_values_give_the_same_quantiles_in_any_order():
    """Particles of one hardness (to rounding) and unequal volume (a constant law, the media
    cap): the midpoint rule depends on the order of ties, so ties are ordered by weight."""
    values = np.array([1.0, 2.0, 2.0 * (1 + 1e-15), 2.0 * (1 - 1e-15), 3.0])  # to rounding
    weights = np.array([1.0, 5.0, 0.5, 2.0, 1.0])
    reference = weighted_quantiles(values, weights, [0.1, 0.2, 0.5, 0.9])
    rng = np.random.default_rng(0)
    for _ in range(20):
        order = rng.permutation(len(values))
        np.testing.assert_allclose(
            weighted_quantiles(values[order], weights[order], [0.1, 0.2, 0.5, 0.9]),
            reference,
            rtol=1e-14,
        )
    # by hand, of the total 9.5: 1 at midpoint 0.5, the ties by weight 0.5, 2, 5 at 1.25, 2.5,
    # 6; q = 0.1 is 0.95 of 9.5, so 1 + (0.95 - 0.5) / (1.25 - 0.5) (5 first would give 1.15)
    assert reference[0] == pytest.approx(1.6)


def test_quantiles_under_other_weights_leave_out_values_of_none():
    """A species held by the particles of 1 and 4 (equal shares), none by those of 2 and 3:
    its median is midway, 2.5, whatever the others' sizes.  With them in, their midpoints sat
    at exactly one half of the total, and rounding picked 2 or 3."""
    sizes = Sorted(np.array([1.0, 2.0, 3.0, 4.0]), np.ones(4))
    species = np.array([1.0, 0.0, 0.0, 1.0])
    assert sizes.quantiles_by(species, [0.5])[0] == pytest.approx(2.5)
    # the same with the share a hair either side of one half: no jump
    for share in (1 - 1e-15, 1 + 1e-15):
        tilted = np.array([1.0, 0.0, 0.0, share])
        assert sizes.quantiles_by(tilted, [0.5])[0] == pytest.approx(2.5)


def test_the_histogram_is_numpys_with_the_weight_outside_the_bins_apart():
    rng = np.random.default_rng(1)
    edges = np.logspace(-8, -2, 61)
    values = 10.0 ** rng.uniform(-9, -1, 5000)  # a tenth below the bins and a tenth above
    values[:50] = edges[rng.integers(0, 61, 50)]  # values on edges: [e_i, e_i+1), last closed
    weights = rng.uniform(0.1, 2.0, 5000)
    expected, _ = np.histogram(values, bins=edges, weights=weights)
    histogram, below, above = Sorted(values, weights).histogram(edges)
    np.testing.assert_allclose(histogram, expected, rtol=1e-12)
    assert below == pytest.approx(np.sum(weights[values < edges[0]]), rel=1e-12)
    assert above == pytest.approx(np.sum(weights[values > edges[-1]]), rel=1e-12)
    assert histogram.sum() + below + above == pytest.approx(weights.sum(), rel=1e-12)


def test_a_histogram_asked_again_is_the_same_and_its_answer_the_callers_own():
    """A Sorted that a record reuses gives its histogram again from the first answer: the
    same numbers for the same edges, unchanged by what a caller did to the first array, and
    the histogram of other edges where they differ."""
    rng = np.random.default_rng(2)
    values, weights = 10.0 ** rng.uniform(-7, -3, 500), rng.uniform(0.1, 2.0, 500)
    edges = np.logspace(-8, -2, 61)
    sizes = Sorted(values, weights)
    first, below, above = sizes.histogram(edges)
    expected = first.copy()
    first[:] = -1.0  # the caller's to change
    again, below_again, above_again = sizes.histogram(edges)
    np.testing.assert_array_equal(again, expected)
    assert (below_again, above_again) == (below, above)
    coarse = np.logspace(-8, -2, 7)
    np.testing.assert_allclose(
        sizes.histogram(coarse)[0], np.histogram(values, coarse, weights=weights)[0], rtol=1e-12
    )


def test_weighted_mean_stays_within_the_values():
    values = np.full(3, 0.1)
    assert weighted_mean(values, np.array([1.0, 2.0, 3.0])) == 0.1


def test_ties_among_untied_values_are_ordered_by_weight_in_place():
    """Only the tied particles are sorted again: each group of ties by weight, in the place
    the values' order gives it, the untied values around them untouched."""
    rng = np.random.default_rng(2)
    levels = np.arange(1.0, 41.0)  # 40 distinct values; every fourth carries a group of ties
    values, weights, expected = [], [], []
    for level in levels:
        if level % 4:
            values.append(level)
            weights.append(rng.uniform(0.5, 2.0))
            expected.append((level, weights[-1]))
            continue
        for w in rng.uniform(0.5, 2.0, 3):  # three ties to rounding, of unequal weight
            values.append(level * (1 + rng.uniform(-3e-16, 3e-16)))
            weights.append(w)
            expected.append((level, w))
    values, weights = np.array(values), np.array(weights)
    shuffle = rng.permutation(len(values))
    sorted_ = Sorted(values[shuffle], weights[shuffle])
    expected.sort()  # by level, then weight: worked out without the code under test
    np.testing.assert_array_equal(sorted_.weights, [w for _, w in expected])
    np.testing.assert_allclose(sorted_.values, [v for v, _ in expected], rtol=1e-15)
    np.testing.assert_array_equal(sorted_.cumulative, np.cumsum([w for _, w in expected]))


def _populations():
    """Distinct values; fracture halves (ties of one weight); small groups of unequal ties;
    one group of unequal ties too large for kernel.c (left to numpy)."""
    rng = np.random.default_rng(3)
    distinct = rng.uniform(1e-6, 1e-4, 3000)
    yield distinct, distinct**3
    halves = np.repeat(distinct[:1500], 2)
    yield halves, halves**3
    capped = np.where(
        rng.uniform(size=3000) < 0.1, 2.5e9 * (1 + rng.uniform(-1e-15, 1e-15, 3000)), 1e9 * distinct
    )
    yield capped, rng.uniform(1.0, 2.0, 3000)
    small = np.repeat(distinct[:600], 5) * (1 + rng.uniform(-1e-14, 1e-14, 3000))
    yield small, rng.uniform(1.0, 2.0, 3000)


@pytest.mark.skipif(library() is None, reason="no C compiler: numpy's arrays are the only ones")
@pytest.mark.parametrize("case", range(4))
def test_the_compiled_sorted_arrays_are_numpys_to_the_bit(case):
    values, weights = list(_populations())[case]
    order = np.argsort(values)
    expected_order = order.copy()
    v, w, cumulative, _ = _numpy_pass(values, weights, expected_order)
    expected = v, w, cumulative, midpoints(w, cumulative)  # the midpoints: record.c's
    result = sorted_pass(values, weights, order, TIE)
    if case == 2:  # 300 ties at the cap: reordered by numpy, the order left as it was
        assert result is None
        np.testing.assert_array_equal(order, np.argsort(values))
        return
    np.testing.assert_array_equal(order, expected_order)
    for got, want in zip(result[0], expected, strict=True):
        np.testing.assert_array_equal(got, want)
