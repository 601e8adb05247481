"""The estimator on a simulator with a known answer: a saturating curve with noisy runs.

y(t) = a (1 - exp(-t / tau)), each run with 1 % independent noise (its seed's), against
data made at a = 2, tau = 1.5 with 2 % noise.  The analytic problem runs in microseconds,
so the estimator's coverage can be checked over many data sets.
"""

import numpy as np
import pytest

from sweep.calibration import misfit
from sweep.calibration.data import Series
from sweep.calibration.estimate import Evaluation, Problem, estimate

TIMES = np.linspace(0.2, 6.0, 20)
TRUTH = (2.0, 1.5)
BOUNDS = ((1.0, 3.0), (0.5, 5.0))
SEEDS = 4


def curve(a, tau):
    return a * (1 - np.exp(-TIMES / tau))


class Saturating(Problem):
    """Parameters a (linear in u) and tau (log in u), and optionally one that does nothing."""

    def __init__(self, data: np.ndarray, idle=False):
        self.k = 3 if idle else 2
        self.base_u = np.full(self.k, 0.5)
        self.series = [Series("y", "1", TIMES, data, None, "data", "y")]
        self.calls = 0

    @staticmethod
    def values(u):
        (a0, a1), (t0, t1) = BOUNDS
        return a0 + u[0] * (a1 - a0), t0 * (t1 / t0) ** u[1]

    def evaluate(self, points, stage):
        results = []
        for u in points:
            a, tau = self.values(u)
            key = int(np.round(np.asarray(u) * 1e9).sum()) % 2**32
            runs = [
                [
                    curve(a, tau)
                    * (1 + 0.01 * np.random.default_rng([s, key]).standard_normal(len(TIMES)))
                ]
                for s in range(SEEDS)
            ]
            e = Evaluation(np.array(u), runs, 0.0, stage)
            e.deviance = self.deviance(e.mean, e.var)
            results.append(e)
        self.calls += len(points)
        return results

    def deviance(self, mean, var):
        return misfit.deviance(self.series, mean, var, SEEDS)


def data(seed):
    rng = np.random.default_rng(1000 + seed)
    return curve(*TRUTH) * (1 + 0.02 * rng.standard_normal(len(TIMES)))


def test_the_estimates_and_their_intervals_cover_the_truth():
    covered, close = 0, 0
    trials = 10
    for seed in range(trials):
        problem = Saturating(data(seed))
        result = estimate(problem)
        values = problem.values(result.u)
        lows = problem.values([p.low for p in result.profiles])
        highs = problem.values([p.high for p in result.profiles])
        covered += all(lo <= t <= hi for lo, t, hi in zip(lows, TRUTH, highs, strict=True))
        close += all(abs(v - t) <= 0.05 * t for v, t in zip(values, TRUTH, strict=True))
        assert result.converged and result.positive_definite
    # 95 % intervals of two parameters: both cover in about 90 % of data sets; in 10 trials
    # fewer than 7 would happen with probability about 1 %
    assert covered >= 7
    assert close == trials


def test_a_parameter_the_data_do_not_see_has_an_interval_over_its_whole_range():
    problem = Saturating(data(0), idle=True)
    result = estimate(problem)
    idle = result.profiles[2]
    assert idle.low_at_bound and idle.high_at_bound
    assert (idle.low, idle.high) == (0.0, 1.0)
    assert not (result.profiles[0].low_at_bound or result.profiles[0].high_at_bound)


def test_the_correlation_of_amplitude_and_time_scale_has_the_sign_of_their_trade_off():
    # a larger amplitude with a longer time scale keeps the early rise a t / tau: the two
    # are positively correlated
    result = estimate(Saturating(data(1)))
    assert result.correlation[0, 1] > 0.2
    assert result.correlation[0, 0] == pytest.approx(1.0)
