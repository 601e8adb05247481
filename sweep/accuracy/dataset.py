"""accuracy.nc: the study's results as a labelled dataset."""

import json

import numpy as np
import xarray as xr

from model import MODEL_VERSION
from model.engine.engine import output_times
from sweep.accuracy.plan import RADIAL_NOTE, RESOLUTION, TOLERANCE, Plan
from sweep.accuracy.statistics import Row

# --- the dataset ----------------------------------------------------------------------------


def _var(dims, values, units, long_name, **attrs):
    return (dims, values, {"units": units, "long_name": long_name, **attrs})


FLAG = {
    "flag_values": np.array([0, 1], dtype=np.int8),
    "flag_meanings": "not_resolvable resolvable",
}

#: The results of each setting and quantity (all relative L2 norms but the flags): long names.
SETTING_RESULTS = {
    "error_mean": "mean over seeds of the relative L2 error",
    "error_ci_low": "lower end of the 95 % confidence interval of the mean error (floored at 0)",
    "error_ci_high": "upper end of the 95 % confidence interval of the mean error",
    "bias": "relative L2 error of the seed-mean trajectory (systematic error)",
    "bias_noise": "noise of the bias estimate: the seed mean's and the reference's",
    "spread": "RMS relative L2 deviation of a single run from the seed mean (random error)",
    "resolvable": f"1 when the error's CI lies above {RESOLUTION:g} noise floors",
    "bias_resolvable": f"1 when the bias exceeds {RESOLUTION:g} times its noise",
}


def _per_quantity(rows, name, quantities) -> np.ndarray:
    """A result of `row_errors` for every row (first axis) and quantity (second)."""
    return np.array([[row.errors[q][name] for q in quantities] for row in rows])


def _setting_results(rows, quantities) -> dict:
    data = {}
    for name, long_name in SETTING_RESULTS.items():
        values = _per_quantity(rows, name, quantities)
        flag = values.dtype == bool  # netCDF has no booleans: 0/1 flags
        data[name] = _var(
            ("setting", "quantity"),
            values.astype(np.int8) if flag else values,
            "1",
            long_name,
            **(FLAG if flag else {}),
        )
    return data


def study_dataset(plan: Plan, rows, reference, crn, units) -> xr.Dataset:
    """The study's results; the last row is the recommended combination; `units`: quantity
    -> the engine's units of that trajectory."""
    times = np.array([row.measurement.wall_times for row in rows])
    data = {
        "error": _var(
            ("setting", "quantity", "seed"),
            _per_quantity(rows, "error", plan.quantities),
            "1",
            "relative L2 error over time of one run against the reference mean",
        ),
        **_setting_results(rows, plan.quantities),
        "wall_time": _var(("setting", "seed"), times, "s", "wall time of each seed's run"),
        "wall_time_min": _var(("setting",), times.min(axis=1), "s", "minimum wall time of a run"),
        "wall_time_median": _var(
            ("setting",), np.median(times, axis=1), "s", "median wall time of a run"
        ),
        "wall_time_warmup": _var(
            ("setting",),
            np.array([r.measurement.warmup_time for r in rows]),
            "s",
            "wall time of the untimed warm-up run",
        ),
        "noise_floor": _var(
            ("quantity",),
            np.array([reference[q]["floor"] for q in plan.quantities]),
            "1",
            "relative L2 norm of the standard error of the reference mean",
        ),
        **_trajectory_vars(rows, reference, units, plan.quantities),
        **_crn_vars(crn),
    }
    return xr.Dataset(data, coords=_coords(plan, rows), attrs=_attrs(plan, rows[-1]))


def _trajectory_vars(rows, reference, units, quantities) -> dict:
    data = {}
    for q in quantities:
        data[f"reference_{q}"] = _var(
            ("time",),
            reference[q]["mean"],
            units[q],
            f"reference {q}: mean of {reference[q]['runs']} runs at the finest setting",
        )
        data[f"reference_{q}_standard_error"] = _var(
            ("time",),
            reference[q]["standard_error"],
            units[q],
            f"standard error of the reference {q}",
        )
        data[f"mean_{q}"] = _var(
            ("setting", "time"),
            np.array([row.errors[q]["mean_trajectory"] for row in rows]),
            units[q],
            f"seed-mean {q} at each setting",
        )
    return data


def _crn_vars(crn) -> dict:
    modes = ("common", "independent")
    spread = np.stack([crn[m]["spread"] for m in modes], axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):  # a zero spread: an infinite ratio
        ratio = crn["independent"]["spread"] / crn["common"]["spread"]
        overall = np.sqrt(np.mean(spread[:, 1] ** 2)) / np.sqrt(np.mean(spread[:, 0] ** 2))
    return {
        "d50_difference_spread": _var(
            ("pair", "random_numbers"),
            spread,
            "m",
            "RMS over time of the spread (sd across seeds) of the d50 "
            "difference between adjacent velocities",
        ),
        "d50_difference": _var(
            ("pair", "random_numbers"),
            np.stack([crn[m]["difference"] for m in modes], axis=1),
            "m",
            "RMS over time of the seed-mean d50 difference between adjacent velocities",
        ),
        "crn_spread_ratio": _var(
            ("pair",),
            ratio,
            "1",
            "spread of d50 differences: independent over common random numbers",
        ),
        "crn_spread_ratio_overall": _var(
            (), overall, "1", "RMS spread over the pairs: independent over common"
        ),
    }


def _coords(plan: Plan, rows) -> dict:
    velocities = np.array(plan.velocities)
    return {
        "setting": _var(("setting",), np.arange(len(rows)), "1", "study setting"),
        "knob": ("setting", [r.knob for r in rows], {"long_name": "numerical knob varied"}),
        "value": _var(
            ("setting",),
            np.array([r.value for r in rows]),
            "1",
            "value of the knob varied (NaN: the recommended combination)",
        ),
        "value_label": ("setting", [r.label for r in rows], {"long_name": "the value as text"}),
        **{
            name: _var(
                ("setting",),
                np.array([r.numerics[name] for r in rows]),
                "1",
                f"numerics.{name} of the runs",
            )
            for name, value in plan.reference.items()
            if not isinstance(value, str)  # numerics.kernel is held, not studied
        },
        **{  # a categorical knob's values as text (its `value` is their place)
            knob.name: (
                "setting",
                [r.numerics[knob.name] for r in rows],
                {"long_name": f"numerics.{knob.name} of the runs"},
            )
            for knob, _ in plan.knobs
            if knob.categorical
        },
        "quantity": ("quantity", list(plan.quantities), {"long_name": "trajectory compared"}),
        "seed": _var(
            ("seed",),
            np.arange(plan.seeds),
            "1",
            "replicate number of each setting's runs (campaign seed)",
        ),
        "time": _var(
            ("time",),
            output_times(plan.scene.milling_time, plan.scene.output_interval),
            "s",
            "milling time",
            standard_name="time",
        ),
        "velocity": _var(("velocity",), velocities, "m s-1", "impact velocities of the CRN check"),
        "pair": _var(("pair",), np.arange(len(velocities) - 1), "1", "pair of adjacent velocities"),
        "velocity_low": _var(("pair",), velocities[:-1], "m s-1", "lower velocity of the pair"),
        "velocity_high": _var(("pair",), velocities[1:], "m s-1", "higher velocity of the pair"),
        "random_numbers": (
            "random_numbers",
            ["common", "independent"],
            {"long_name": "random streams shared by all sweep points or not"},
        ),
    }


def _attrs(plan: Plan, recommended: Row) -> dict:
    attrs = {
        "title": "masweep work-precision study: accuracy against wall time per numerical knob",
        "campaign": plan.campaign,
        "scene_id": plan.scene.digest(),
        "scene_label": plan.scene.label,
        "scene": json.dumps(plan.scene.to_dict(), sort_keys=True),
        "model_version": MODEL_VERSION,
        "campaign_seed": plan.scene.seed,
        "seeds": plan.seeds,
        "reference_seeds": plan.reference_seeds,
        "crn_seeds": plan.crn_seeds,
        "knobs": " ".join(knob.name for knob, _ in plan.knobs),
        "scene_numerics": ", ".join(
            f"{k}={v:g}" if isinstance(v, int | float) else f"{k}={v}"
            for k, v in plan.scene.numerics.items()
        ),
        "knobs_not_swept": " ".join(plan.skipped) or "none",
        "radial_discretisation": RADIAL_NOTE,
        "tolerance": TOLERANCE,
        "resolution_noise_floors": RESOLUTION,
        "confidence": 0.95,
        "Conventions": "CF-1.10",
    }
    for knob, values in plan.knobs:
        attrs[f"reference_{knob.name}"] = values[-1]
        attrs[f"recommended_{knob.name}"] = recommended.numerics[knob.name]
    attrs["recommended_under_tolerance"] = int(recommended.under_tolerance())
    return attrs
