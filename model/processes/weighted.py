"""Weighted statistics of a particle population (weights: the powder volume each holds)."""

import numpy as np

#: Values closer than this (relative) are equal to rounding: ties.
TIE = 1e-12


class Sorted:
    """Values in ascending order with their weights, for quantiles and histograms from one sort.

    Values equal to rounding are ordered by weight: the midpoint rule below depends on the
    order of tied values of unequal weight, and rounding (or a particle's place in the
    arrays) must not decide it.  numpy's default (SIMD quick) sort, five times faster here
    than a stable one, sorts the values; then only the tied ones (a few of the particles,
    or all at once, as before the first impacts) are sorted again, by tie group and weight.
    Ties of one weight to rounding, such as the two halves of a fracture, give the same
    quantiles in any order: where every tie is of those, the values' order stands.  After
    the sort, `compiled` (kernel.c's pass, model.engine.compiled.stepper.sorted_pass,
    which the engine's records pass in) does the rest in one pass where it can (a record
    costs a fifth less); `_numpy_pass` is the same in numpy, and the tests hold the two
    to the same bits.

    `order`, if given, is numpy's argsort of `values`, or with `kept` another ascending
    order (KeptSort's); `arrays`, if given, `compiled`'s result for it.  The two orders
    differ only among values exactly equal, which numpy's sort leaves in an order of its
    own; where that order would show in a result (values exactly equal of unequal weight
    that no group of ties reorders, here; or particles equal in value and weight that
    differ in `quantiles_by`'s weights), numpy's is taken, so that the results are numpy's
    bit for bit.
    """

    def __init__(self, values, weights, compiled=None, order=None, kept=False, arrays=None):
        order = np.argsort(values) if order is None else order
        if arrays is None and compiled is not None:
            arrays = compiled(values, weights, order, TIE)
        halfway = None  # the midpoints: computed when first asked for, unless `compiled` did
        if arrays is None:
            v, w, cumulative, reordered = _numpy_pass(values, weights, order)
            decided = kept and not reordered and _exact_ties_of_unequal_weight(v, w)
        else:
            (v, w, cumulative, halfway), decided = arrays
        if kept and decided:
            full = Sorted(values, weights, compiled)
            v, w, cumulative, order = full.values, full.weights, full.cumulative, full.order
            halfway = full._midpoints
        self.order, self.values, self.weights, self.cumulative = order, v, w, cumulative
        self._midpoints = halfway
        self._inputs = (values, weights, compiled) if kept else None  # for _order_under
        self._duplicates = None
        # Answers already given: KeptSort hands the same Sorted to the next record where
        # nothing changed, and its quantiles and histogram are then the same too.
        self._quantiles, self._histogram = {}, None

    @property
    def midpoints(self) -> np.ndarray:
        """Each sorted value's midpoint in the running sum of the weights, as a share of
        the total (the midpoint rule's abscissae)."""
        if self._midpoints is None:
            self._midpoints = midpoints(self.weights, self.cumulative)
        return self._midpoints

    def quantiles(self, quantiles) -> np.ndarray:
        """Weighted quantiles, by the midpoint rule on the sorted values."""
        key = tuple(quantiles)
        if key not in self._quantiles:
            self._quantiles[key] = np.interp(quantiles, self.midpoints, self.values)
        return self._quantiles[key].copy()

    def quantiles_by(self, weights, quantiles) -> np.ndarray:
        """The same values' quantiles under other (not all zero) weights, such as a
        species' share of each particle, in the order of this sort.  Values of zero weight
        are left out: they hold none of it, and their midpoints, all equal to the cumulative
        weight before them, would make the interpolation pick one of them by rounding."""
        w = weights[self._order_under(weights)]
        held = w > 0.0
        w = w[held]
        return _midpoint_quantiles(self.values[held], w, np.cumsum(w), quantiles)

    def _order_under(self, weights) -> np.ndarray:
        """This sort's order, or numpy's argsort's where a kept order put particles equal
        in value and weight (next to each other in either order) in another order, and
        they differ in `weights`."""
        if self._inputs is None:
            return self.order
        if self._duplicates is None:
            v, w = self.values, self.weights
            self._duplicates = np.flatnonzero((v[1:] == v[:-1]) & (w[1:] == w[:-1]))
        ours = weights[self.order[self._duplicates]]
        if np.array_equal(ours, weights[self.order[self._duplicates + 1]]):
            return self.order
        return Sorted(*self._inputs).order

    def histogram(self, edges) -> tuple[np.ndarray, float, float]:
        """Weight in each bin [e_i, e_i+1) of ascending `edges` (the last closed, as numpy's
        histogram), and the weight below the first edge and above the last."""
        if self._histogram is not None and np.array_equal(self._histogram[0], edges):
            counts, below, above = self._histogram[1]
            return counts.copy(), below, above
        bounds = np.concatenate(
            (
                np.searchsorted(self.values, edges[:-1], "left"),
                np.searchsorted(self.values, edges[-1:], "right"),
            )
        )
        cumulative = np.concatenate(([0.0], self.cumulative))
        counted = cumulative[bounds]
        result = np.diff(counted), counted[0], cumulative[-1] - counted[-1]
        self._histogram = (np.array(edges), result)
        return result[0].copy(), result[1], result[2]


#: What a kept pass returns where no value and no weight changed since its last call.
UNCHANGED = "unchanged"


class KeptSort:
    """One quantity's Sorted from record to record, at a cost that follows what changed.

    Between two records few particles may change (hardening-only: about 400 particle-
    impacts a record among 4096 particles), yet a full sort costs the whole population.
    `kept_pass` (one model.engine.compiled.stepper.KeptPass per quantity: kernel.c's
    masweep_kept_sorted) keeps the last record's values and their ascending order: values
    unchanged at their index keep their places in it, only the changed ones are sorted and
    merged in, and Sorted's pass follows in the same call.  Where no value and no weight
    changed, the last Sorted is the answer; where many values changed, numpy's argsort of
    them all is the faster, and the pass keeps its order.  Nothing tracks which particles
    changed: the values are compared, so merges, fractures and the population's packing,
    which move particles between indices, need no care (a value equal to the last one at
    its index has its place among the kept ones whichever particle holds it).  Without
    `kept_pass` every record sorts in full.  Results are Sorted's from numpy's argsort,
    bit for bit (Sorted, `kept`).
    """

    def __init__(self, compiled=None, kept_pass=None):
        self._compiled, self._pass = compiled, kept_pass
        self._last = None

    def __call__(self, values, weights, few_changed=True) -> Sorted:
        """The Sorted of `values` and `weights`.  `few_changed` False (a hint: most values
        likely changed since the last call) sorts in full without trying the kept order;
        the result is the same either way."""
        kept = None if self._pass is None else self._pass(values, weights, few_changed)
        if kept is UNCHANGED and self._last is not None:
            return self._last
        if kept is None or kept is UNCHANGED:
            self._last = Sorted(values, weights, self._compiled)
            return self._last
        order, arrays, merged = kept
        if merged:  # copies: a kept order may have to defer to numpy's (Sorted._order_under)
            values, weights = np.array(values, dtype=float), np.array(weights, dtype=float)
        self._last = Sorted(values, weights, self._compiled, order, merged, arrays)
        return self._last


def _numpy_pass(values, weights, order):
    """Sorted's arrays in numpy (reordering `order` in place where ties differ in weight),
    and whether any group of ties was reordered; kernel.c's masweep_sorted does the same in
    one pass where it can."""
    v, w = values[order], weights[order]
    tied = np.diff(v) <= TIE * np.abs(v[1:])
    if np.any(tied) and np.any(tied & (np.abs(np.diff(w)) > TIE * w[1:])):
        group = np.concatenate(([0], np.cumsum(~tied)))
        member = np.concatenate((tied, [False])) | np.concatenate(([False], tied))
        at = np.flatnonzero(member)  # the groups stay where they are: reorder within
        order[at] = order[at[np.lexsort((w[at], group[at]))]]
        v, w = values[order], weights[order]
        return v, w, np.cumsum(w), True
    return v, w, np.cumsum(w), False


def _exact_ties_of_unequal_weight(v, w) -> bool:
    return bool(np.any((v[1:] == v[:-1]) & (w[1:] != w[:-1])))


def midpoints(weights, cumulative) -> np.ndarray:
    """The midpoint rule's abscissae: each weight's midpoint in their running sum, as a
    share of the total (record.c's record_midpoints computes the same in kernel.c's pass)."""
    return (cumulative - 0.5 * weights) / cumulative[-1]


def _midpoint_quantiles(values, weights, cumulative, quantiles) -> np.ndarray:
    return np.interp(quantiles, midpoints(weights, cumulative), values)


def weighted_quantiles(values, weights, quantiles, compiled=None) -> np.ndarray:
    """Quantiles of `values` weighted by `weights` (midpoint rule on the sorted values;
    `compiled` as for Sorted)."""
    return Sorted(values, weights, compiled).quantiles(quantiles)


def sums_of_products(pairs, compiled=None) -> np.ndarray:
    """np.sum(a * b), or np.sum(a) where b is None, for each pair (a, b): a record's sums
    over the particles (weighted_mean's, Engine.coating_hardness's).  `compiled`
    (model.engine.compiled.stepper.sums_of_products: record.c's one pass for them all)
    gives the same bits, or None where it cannot."""
    sums = None if compiled is None else compiled(pairs)
    if sums is None:
        sums = np.array([np.sum(a) if b is None else np.sum(a * b) for a, b in pairs])
    return sums


def weighted_mean(values, weights, total=None, weighted=None) -> float:
    """Weighted mean, kept within the range of `values` (rounding could step outside it).
    `total` and `weighted`, if given, are np.sum(weights) and np.sum(weights * values),
    which a record takes for several means at once (sums_of_products)."""
    total = np.sum(weights) if total is None else total
    # no BLAS call: its threads stall under load
    mean = (np.sum(weights * values) if weighted is None else weighted) / total
    # np.clip's choice (NaN kept) without its wrappers' cost: 8 us a call, three a record
    return float(min(max(mean, values.min()), values.max()))
