"""The misfit: the Gaussian deviance (-2 log likelihood, up to a constant) of the data.

Each measured series of a quantity, values y at times t, against the model's trajectory m,
the mean over S seeds whose variance between seeds is v (per time), has the variance

- with a standard-deviation column sd:   w = sd^2 + v / S
- without one:                           w = sigma^2 y^2 + v / S

the seeds' noise in m added to the measurement's (the synthetic likelihood of Wood, Nature
466 (2010) 1102).  Without sd the measurement error is relative (sigma, one per series) and
unknown: it takes its most likely value, so that each series weighs by its own scatter and
none by its units.  The deviance of the series is sum(r^2 / w + log w), r = y - m, and D
sums the series; a rise of 3.84 in D is the 95 % likelihood-ratio bound of one parameter.
The data are taken as measurements of the whole powder: the model's finite population
enters only through v.
"""

import math

import numpy as np

from sweep.calibration.data import Series

#: The relative error sigma is sought between these (log scale).
SIGMA_RANGE = (1e-6, 10.0)


def series_deviance(series: Series, mean: np.ndarray, var: np.ndarray, seeds: int) -> float:
    residual2 = (series.values - mean) ** 2
    simulated = np.asarray(var) / seeds
    if series.sd is not None:
        return _gaussian(residual2, series.sd**2 + simulated)
    return _most_likely(residual2, series.values**2, simulated)[0]


def relative_error(series: Series, mean: np.ndarray, var: np.ndarray, seeds: int) -> float:
    """The most likely relative measurement error sigma of a series without sd (else nan)."""
    if series.sd is not None:
        return math.nan
    residual2 = (series.values - mean) ** 2
    return _most_likely(residual2, series.values**2, np.asarray(var) / seeds)[1]


#: log sigma on a grid, every deviance at once, then the parabola through the least three.
_LOG_SIGMA = np.linspace(math.log(SIGMA_RANGE[0]), math.log(SIGMA_RANGE[1]), 241)


def _most_likely(residual2, scale, simulated) -> tuple[float, float]:
    """(deviance, sigma) at the sigma that minimises the deviance of w = sigma^2 scale + sim."""
    if not np.any(simulated > 0):  # closed form: the mean squared relative residual
        sigma2 = max(float(np.mean(residual2 / scale)), SIGMA_RANGE[0] ** 2)
        return _gaussian(residual2, sigma2 * scale), math.sqrt(sigma2)
    variance = np.exp(2 * _LOG_SIGMA)[:, None] * scale[None, :] + simulated[None, :]
    values = np.sum(residual2[None, :] / variance + np.log(variance), axis=1)
    i = int(np.clip(np.argmin(values), 1, len(values) - 2))
    a, b, c = values[i - 1 : i + 2]
    curvature = a - 2 * b + c
    shift = 0.5 * (a - c) / curvature if curvature > 0 else 0.0
    shift = min(max(shift, -1.0), 1.0)
    log_sigma = _LOG_SIGMA[i] + shift * (_LOG_SIGMA[1] - _LOG_SIGMA[0])
    sigma2 = math.exp(2 * log_sigma)
    return _gaussian(residual2, sigma2 * scale + simulated), math.exp(log_sigma)


def _gaussian(residual2: np.ndarray, variance: np.ndarray) -> float:
    return float(np.sum(residual2 / variance + np.log(variance)))


def deviance(series, means, variances, seeds: int) -> float:
    return math.fsum(
        series_deviance(s, m, v, seeds) for s, m, v in zip(series, means, variances, strict=True)
    )


def summary(series: Series, mean: np.ndarray, var: np.ndarray, seeds: int) -> dict:
    """Readable measures of one series' fit: RMS relative error, chi-squared if sd is given,
    the most likely relative measurement error if not."""
    residual = series.values - mean
    measured = series.values != 0
    result = {
        "quantity": series.quantity,
        "file": series.file,
        "points": int(len(residual)),
        "rms_relative_error": float(
            np.sqrt(np.mean((residual[measured] / series.values[measured]) ** 2))
        ),
        "deviance": series_deviance(series, mean, var, seeds),
    }
    if series.sd is not None:
        result["chi_squared"] = float(np.sum(residual**2 / (series.sd**2 + var / seeds)))
    else:
        result["relative_error"] = relative_error(series, mean, var, seeds)
    return result
