"""Work-precision study: what each numerical knob of the engine costs in time and gives in accuracy.

One scene of a campaign is run over the engine's numerical knobs, one knob at a time with
the others held at the reference: the finest setting of every knob, averaged over
`reference_seeds` runs.  For every setting and each headline trajectory y(t) (d50,
hardness_mean, shape_factor_mean):

- error: the relative L2 norm over time ||y - y_ref|| / ||y_ref|| of each of `seeds` runs,
  their mean and its 95 % confidence interval (Student t across seeds);
- bias: the same norm for the mean trajectory of the seeds (what averaging cannot remove),
  and spread: the RMS deviation of a single run from that mean (what averaging removes);
- wall time: one warm-up run, then the minimum and median of the seed runs.

The reference's own uncertainty, the noise floor, is the relative L2 norm of the standard
error of its mean.  An error counts as resolvable when its confidence interval lies above
RESOLUTION noise floors; a bias when it exceeds RESOLUTION times its own noise.  The
reference's own systematic error from each knob is estimated by Richardson extrapolation
from the knob's two finest values.

Recommendation: each knob's cheapest value with every error CI under TOLERANCE; the
combination of those is measured as well and, while over the tolerance, refined.

The engine has no discretisation of the contact zone (radial positions are sampled
continuously, area-uniform), so there is no radial knob.  Each knob declares whether it
matters to a scene (`Knob.applies`); only those are swept.

Variance reduction: the spread across seeds of the d50 differences between adjacent
impact velocities is measured with common random numbers on and off.

Everything is deterministic given the campaign: every run uses the campaign seed, with
replicate numbers 0..seeds-1 at each setting and seeds..seeds+reference_seeds-1 for the
reference (independent of the runs it is compared with).
"""

import dataclasses
import json
import math
import os
import time
import tomllib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import xarray as xr

from model import MODEL_VERSION
from model.engine.engine import output_times, run_scene
from model.scene import ParameterError, Scene, build_scene
from sweep.campaign import Campaign
from sweep.store import HEADLINE, write_netcdf

QUANTITIES = HEADLINE  # d50, hardness_mean, shape_factor_mean
SHORT_NAMES = {"d50": "d50", "hardness_mean": "hardness", "shape_factor_mean": "shape factor"}
TOLERANCE = 0.01  # the "cheapest settings under 1 %" of the recommendation
RESOLUTION = 2.0  # noise floors an error's confidence interval must clear to be resolvable
DEFAULT_SEEDS, QUICK_SEEDS = 5, 3
REFERENCE_SEED_FACTOR = 2  # the reference averages this many times the seeds of a setting
VELOCITY_STEP = 0.1  # without a velocity axis: the scene's velocity -10 % and +10 %
RADIAL_NOTE = (
    "no radial knob: the engine does not discretise the contact zone; radial "
    "positions are sampled continuously (area-uniform over the deformed zone)"
)
VELOCITY_PATH = "mill.impact_velocity"
COMBINATION = "combination"  # knob name of the rows that combine every knob's chosen value
# Two-sided 95 % quantiles of Student's t for 1..30 degrees of freedom (no scipy here).
# fmt: off
T_975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179,
         2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
         2.060, 2.056, 2.052, 2.048, 2.045, 2.042)
# fmt: on


class StudyError(ValueError):
    """Bad input to the study (unknown scene id, incomplete base scene): one line."""


# --- the knobs ------------------------------------------------------------------------------


def _always(scene: Scene) -> bool:
    return True


@dataclasses.dataclass(frozen=True)
class Knob:
    name: str  # the numerics field it sets
    long_name: str
    values: tuple  # coarse to fine: the last one is the reference
    quick_values: tuple
    applies: Callable[[Scene], bool] = _always  # does the knob matter to this scene?
    guide_exponent: float | None = None  # error ~ value^exponent, drawn as a guide
    bias_order: float = 1.0  # systematic error ~ value^bias_order (for the reference's own)

    def label(self, value) -> str:
        return f"{value:g}"


KNOBS = (
    # Monte Carlo noise of the population: matters to every scene.
    Knob(
        "particles",
        "simulation particles",
        (256, 512, 1024, 2048, 4096, 8192, 16384),
        (32, 64, 128),
        guide_exponent=-0.5,
        bias_order=-1.0,  # the bias of a finite population: O(1/N)
    ),
    # The time step: matters to every scene (p = 1 gives each particle exactly one impact
    # per step; smaller p approaches a Poisson process of impacts).
    Knob(
        "catch_probability",
        "largest share of particles caught in one time step",
        (1.0, 0.5, 0.25, 0.125),
        (1.0, 0.5),
        bias_order=1.0,  # a first-order time step
    ),
)


# --- the scene and the plan -----------------------------------------------------------------


def base_scene(campaign: Campaign) -> Scene:
    """The campaign's [scene] table itself, without any sweep value."""
    spec = tomllib.loads(campaign.text)["scene"]
    try:
        return build_scene(
            spec,
            seed=campaign.seed,
            common_random_numbers=campaign.common_random_numbers,
            label="base scene ([scene] without the sweep)",
        )
    except ParameterError as error:
        raise StudyError(
            f"{campaign.path}: {error}: the [scene] table alone is not a complete "
            "scene; choose one of the sweep's with --scene ID"
        ) from None


def select_scene(campaign: Campaign, scene_id: str | None) -> Scene:
    if scene_id is None:
        return base_scene(campaign)
    for entry in campaign.scenes:
        if entry.id == scene_id:
            return entry.scene
    ids = [entry.id for entry in campaign.scenes]
    shown = ", ".join(ids[:3]) + (
        f" (and {len(ids) - 3} more; `masweep expand` lists them)" if len(ids) > 3 else ""
    )
    raise StudyError(f"{campaign.path}: no scene with id {scene_id!r}; valid ids: {shown}")


def study_velocities(campaign: Campaign, scene: Scene) -> tuple[float, ...]:
    """Impact velocities for the common-random-numbers check, ascending."""
    axis = next((a for a in campaign.axes if a.path == VELOCITY_PATH), None)
    if axis is not None and len(axis.values) > 1:
        return tuple(sorted(float(v) for v in axis.values))
    v = scene.mill.impact_velocity
    return ((1.0 - VELOCITY_STEP) * v, v, (1.0 + VELOCITY_STEP) * v)


@dataclasses.dataclass(frozen=True)
class Plan:
    campaign: str
    scene: Scene
    knobs: tuple[tuple[Knob, tuple], ...]  # each knob that applies, with its values
    skipped: tuple[str, ...]  # knobs that do not matter to the scene
    seeds: int
    reference_seeds: int
    velocities: tuple[float, ...]

    @property
    def reference(self) -> dict:
        """The finest value of every knob, the scene's own numerics for the rest."""
        return {**self.scene.numerics, **{knob.name: values[-1] for knob, values in self.knobs}}

    def settings(self) -> list[tuple[Knob, object, dict]]:
        """(knob, value, numerics) of every row, coarse to fine, knob by knob."""
        return [
            (knob, value, {**self.reference, knob.name: value})
            for knob, values in self.knobs
            for value in values
        ]

    @property
    def crn_seeds(self) -> int:
        """Seeds of the common-random-numbers check: its runs are cheap, its spreads noisy."""
        return self.reference_seeds

    def run_count(self) -> int:
        """Engine runs of the whole study, for a progress bar (repeated settings included)."""
        per_setting = 1 + self.seeds  # warm-up and seeds
        crn = 2 * len(self.velocities) * self.crn_seeds
        return per_setting * (len(self.settings()) + 1) + self.reference_seeds + crn


def plan_study(
    campaign: Campaign, scene: Scene, *, seeds: int | None = None, quick: bool = False, knobs=KNOBS
) -> Plan:
    seeds = seeds or (QUICK_SEEDS if quick else DEFAULT_SEEDS)
    chosen = tuple(
        (knob, knob.quick_values if quick else knob.values) for knob in knobs if knob.applies(scene)
    )
    skipped = tuple(knob.name for knob in knobs if not knob.applies(scene))
    return Plan(
        campaign=campaign.name,
        scene=scene,
        knobs=chosen,
        skipped=skipped,
        seeds=seeds,
        reference_seeds=REFERENCE_SEED_FACTOR * seeds,
        velocities=study_velocities(campaign, scene),
    )


# --- statistics -----------------------------------------------------------------------------


def relative_l2(values, reference) -> np.ndarray:
    """||values - reference|| / ||reference|| over the last axis (time)."""
    return np.linalg.norm(values - reference, axis=-1) / np.linalg.norm(reference, axis=-1)


def t_quantile(degrees_of_freedom: int) -> float:
    if degrees_of_freedom <= len(T_975):
        return T_975[degrees_of_freedom - 1]
    z = 1.959964  # Cornish-Fisher beyond the table
    return z + (z**3 + z) / (4 * degrees_of_freedom)


def confidence_interval(samples, axis=-1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean and 95 % confidence interval of the mean along `axis` (errors: floored at 0)."""
    n = samples.shape[axis]
    mean = samples.mean(axis=axis)
    half = t_quantile(n - 1) * samples.std(axis=axis, ddof=1) / math.sqrt(n)
    return mean, np.maximum(mean - half, 0.0), mean + half


def spread_norm(runs, scale) -> float:
    """RMS over runs (run x time) of the L2 norm of each run's deviation from their mean, / scale.

    Divided by runs - 1, like a sample variance: the random error of one run.
    """
    deviation = runs - runs.mean(axis=0)
    return float(np.sqrt(np.sum(deviation**2) / (len(runs) - 1)) / scale)


# --- running --------------------------------------------------------------------------------


class Observer:
    """What a study reports while it runs (for a progress bar); the default ignores it."""

    def planned(self, runs: int) -> None:
        """`runs` more engine runs than announced so far (requested runs, repeats included)."""

    def advance(self, runs: int) -> None:
        """`runs` requested runs are done (a repeat of an earlier one counts as done at once)."""


@dataclasses.dataclass
class Measurement:
    """The runs of one numerics setting: trajectories (quantity -> seed x time), wall times."""

    trajectories: dict
    wall_times: np.ndarray
    warmup_time: float


class Runner:
    """Runs scenes once each (keyed by the scene's id) and reports every run requested."""

    def __init__(self, observer: Observer):
        self.observer = observer
        self.engine_runs = 0
        self.units: dict[str, str] = {}  # quantity -> units, as the engine gives them
        self.done: dict[str, tuple[xr.Dataset, float]] = {}
        self.measured: dict[str, Measurement] = {}

    def run(self, scene: Scene) -> tuple[xr.Dataset, float]:
        key = scene.digest()
        if key not in self.done:
            self.done[key] = self.timed(scene)
        self.observer.advance(1)
        return self.done[key]

    def trajectories(self, scenes) -> dict:
        return _stack([self.run(scene)[0] for scene in scenes])

    def measure(self, scene: Scene, replicates) -> Measurement:
        """One untimed warm-up, then one timed run per replicate (shared between rows)."""
        key = scene.with_random(replicate=0).digest()
        if key in self.measured:
            self.observer.advance(1 + len(replicates))
            return self.measured[key]
        warmup = self.timed(scene.with_random(replicate=replicates[0]))[1]
        self.observer.advance(1)
        runs = [self.run(scene.with_random(replicate=r)) for r in replicates]
        self.measured[key] = Measurement(
            trajectories=_stack([ds for ds, _ in runs]),
            wall_times=np.array([seconds for _, seconds in runs]),
            warmup_time=warmup,
        )
        return self.measured[key]

    def timed(self, scene: Scene) -> tuple[xr.Dataset, float]:
        self.engine_runs += 1
        start = time.perf_counter()
        ds = run_scene(scene)
        seconds = time.perf_counter() - start
        self.units = {q: ds[q].attrs["units"] for q in QUANTITIES}
        return ds, seconds


def _stack(datasets) -> dict:
    """quantity -> (run, time) array of the runs' trajectories."""
    return {q: np.stack([ds[q].values for ds in datasets]) for q in QUANTITIES}


def with_velocity(scene: Scene, velocity: float) -> Scene:
    return dataclasses.replace(scene, mill=scene.mill.replace(impact_velocity=velocity))


# --- the study ------------------------------------------------------------------------------


@dataclasses.dataclass
class Row:
    """One setting of the table: a knob's value (or a combination), its runs and errors."""

    knob: str
    value: float  # NaN for a combination
    label: str
    numerics: dict
    measurement: Measurement
    errors: dict  # quantity -> row_errors' results

    @property
    def min_time(self) -> float:
        return float(np.min(self.measurement.wall_times))

    def under_tolerance(self) -> bool:
        return all(self.errors[q]["error_ci_high"] < TOLERANCE for q in QUANTITIES)

    def worst_error(self) -> float:
        return max(self.errors[q]["error_ci_high"] for q in QUANTITIES)


class Study:
    """The runs of one plan: measured rows against one reference."""

    def __init__(self, plan: Plan, observer: Observer):
        self.plan = plan
        self.runner = Runner(observer)
        self.seeds = tuple(range(plan.seeds))
        reference_scene = plan.scene.with_numerics(**plan.reference)
        self.reference = summarise_reference(
            self.runner.trajectories(
                reference_scene.with_random(replicate=plan.seeds + r)
                for r in range(plan.reference_seeds)
            )
        )

    def row(self, knob: str, value: float, label: str, numerics: dict) -> Row:
        measurement = self.runner.measure(self.plan.scene.with_numerics(**numerics), self.seeds)
        return Row(
            knob, value, label, numerics, measurement, row_errors(measurement, self.reference)
        )

    def knob_rows(self) -> list[Row]:
        return [
            self.row(knob.name, float(value), knob.label(value), numerics)
            for knob, value, numerics in self.plan.settings()
        ]

    def combination(self, choice: dict) -> Row:
        numerics = {**self.plan.reference, **choice}
        return self.row(COMBINATION, math.nan, _numerics_label(self.plan, numerics), numerics)


def run_study(plan: Plan, observer: Observer | None = None) -> xr.Dataset:
    """Run every setting, the reference and the common-random-numbers check; return the results."""
    start, load_at_start = time.perf_counter(), os.getloadavg()[0]
    study = Study(plan, observer or Observer())
    rows = study.knob_rows()
    combinations = verified_combination(study, rows)
    crn = crn_study(plan, study.runner)
    ds = study_dataset(plan, rows + combinations, study.reference, crn, study.runner.units)
    ds["reference_bias_estimate"] = reference_bias_estimate(ds, [knob for knob, _ in plan.knobs])
    ds.attrs["study_wall_time_s"] = time.perf_counter() - start
    ds.attrs["engine_runs"] = study.runner.engine_runs
    ds.attrs["machine"] = _machine_note(load_at_start)
    return ds


def _machine_note(load_at_start: float) -> str:
    """What else the machine was doing: the timings are only as good as this."""
    return (
        f"{os.cpu_count()} CPUs; 1-minute load average {load_at_start:.2f} at the start, "
        f"{os.getloadavg()[0]:.2f} at the end"
    )


def _numerics_label(plan: Plan, numerics: dict) -> str:
    return ", ".join(f"{knob.name}={knob.label(numerics[knob.name])}" for knob, _ in plan.knobs)


def summarise_reference(runs: dict) -> dict:
    """Per quantity: the reference mean, its standard error and the noise floor.

    The noise floor is the relative L2 norm of the standard error of the mean.
    """
    summary = {}
    for q, trajectories in runs.items():
        mean = trajectories.mean(axis=0)
        standard_error = trajectories.std(axis=0, ddof=1) / math.sqrt(len(trajectories))
        floor = float(np.linalg.norm(standard_error) / np.linalg.norm(mean))
        summary[q] = {
            "runs": len(trajectories),
            "mean": mean,
            "standard_error": standard_error,
            "floor": floor,
        }
    return summary


def row_errors(measurement: Measurement, reference: dict) -> dict:
    """Per quantity: errors of each seed, their CI, the bias and the spread of a single run."""
    result = {}
    for q in QUANTITIES:
        runs, ref, floor = measurement.trajectories[q], reference[q]["mean"], reference[q]["floor"]
        error = relative_l2(runs, ref)
        mean, low, high = confidence_interval(error)
        spread = spread_norm(runs, np.linalg.norm(ref))
        result[q] = {
            "error": error,
            "error_mean": mean,
            "error_ci_low": low,
            "error_ci_high": high,
            "bias": relative_l2(runs.mean(axis=0), ref),
            "spread": spread,
            # the bias carries the noise of both means: this setting's and the reference's
            "bias_noise": math.hypot(floor, spread / math.sqrt(len(error))),
            "mean_trajectory": runs.mean(axis=0),
        }
        result[q]["resolvable"] = bool(low > RESOLUTION * floor)
        result[q]["bias_resolvable"] = bool(
            result[q]["bias"] > RESOLUTION * result[q]["bias_noise"]
        )
    return result


# --- the recommendation ---------------------------------------------------------------------


def cheapest_under_tolerance(plan: Plan, rows: list[Row]) -> dict:
    """Per knob: the index in its values of the cheapest one whose every error CI lies under
    TOLERANCE (others at the reference), or of the finest when none does.

    Cheapest by the minimum wall time: the measure least disturbed by other load.
    """
    choice = {}
    for knob, values in plan.knobs:
        good = [
            (row.min_time, i)
            for i, row in enumerate(_rows_of(rows, knob.name))
            if row.under_tolerance()
        ]
        choice[knob.name] = min(good)[1] if good else len(values) - 1
    return choice


def _rows_of(rows: list[Row], knob: str) -> list[Row]:
    return [row for row in rows if row.knob == knob]


def verified_combination(study: Study, rows: list[Row]) -> list[Row]:
    """Combine every knob's cheapest value and measure the combination; while its errors
    exceed the tolerance (errors of several knobs add up), refine the knob with the largest
    error at its chosen value by one step.  Returns every combination tried, the last one
    the recommendation."""
    plan = study.plan
    index = cheapest_under_tolerance(plan, rows)
    own = {knob.name: _rows_of(rows, knob.name) for knob, _ in plan.knobs}
    tried = []
    while True:
        if tried:  # the plan counted one combination
            study.runner.observer.planned(1 + plan.seeds)
        tried.append(
            study.combination({knob.name: values[index[knob.name]] for knob, values in plan.knobs})
        )
        coarser = [name for name, i in index.items() if i < len(own[name]) - 1]
        if tried[-1].under_tolerance() or not coarser:
            return tried
        worst = max(coarser, key=lambda name: own[name][index[name]].worst_error())
        index[worst] += 1


def reference_bias_estimate(ds: xr.Dataset, knobs: list[Knob]) -> xr.DataArray:
    """The reference's own systematic error from each knob: Richardson from the two finest values.

    With a bias ~ value^k (`Knob.bias_order`), the measured bias b2 of the second-finest
    value v2 against the finest v1 is c (v2^k - v1^k), so the finest itself carries c v1^k.
    NaN where b2 is not resolvable (nothing to extrapolate) or the knob has one value.
    """
    estimates = []
    for knob in knobs:
        rows = _knob_rows(ds, knob.name)
        if len(rows) < 2:
            estimates.append(np.full(len(QUANTITIES), np.nan))
            continue
        finest, second = rows[-1], rows[-2]
        v1, v2 = float(ds["value"][finest]), float(ds["value"][second])
        factor = v1**knob.bias_order / (v2**knob.bias_order - v1**knob.bias_order)
        bias = (
            ds["bias"].isel(setting=second).where(ds["bias_resolvable"].isel(setting=second) == 1)
        )
        estimates.append((abs(factor) * bias).values)
    return xr.DataArray(
        np.array(estimates),
        dims=("swept_knob", "quantity"),
        coords={
            "swept_knob": (
                "swept_knob",
                [k.name for k in knobs],
                {"long_name": "knob the estimate is for"},
            )
        },
        attrs={
            "units": "1",
            "long_name": "estimated systematic error of the reference from this "
            "knob (Richardson from its two finest values; NaN: bias not resolvable)",
        },
    )


# --- common random numbers ------------------------------------------------------------------


def crn_study(plan: Plan, runner: Runner) -> dict:
    """Spread across seeds of d50 differences between adjacent velocities, CRN on and off.

    Run at the scene's own numerics: the ones a campaign sweep would use.
    """
    result = {}
    for mode, common in (("common", True), ("independent", False)):
        d50 = np.stack(
            [
                runner.trajectories(
                    with_velocity(plan.scene, v).with_random(
                        replicate=r, common_random_numbers=common
                    )
                    for r in range(plan.crn_seeds)
                )["d50"]
                for v in plan.velocities
            ]
        )  # velocity x seed x time
        differences = np.diff(d50, axis=0)  # pair x seed x time
        result[mode] = {
            "spread": np.sqrt(np.mean(differences.std(axis=1, ddof=1) ** 2, axis=-1)),
            "difference": np.sqrt(np.mean(differences.mean(axis=1) ** 2, axis=-1)),
        }
    return result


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


def _per_quantity(rows, name) -> np.ndarray:
    """A result of `row_errors` for every row (first axis) and quantity (second)."""
    return np.array([[row.errors[q][name] for q in QUANTITIES] for row in rows])


def _setting_results(rows) -> dict:
    data = {}
    for name, long_name in SETTING_RESULTS.items():
        values = _per_quantity(rows, name)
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
            _per_quantity(rows, "error"),
            "1",
            "relative L2 error over time of one run against the reference mean",
        ),
        **_setting_results(rows),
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
            np.array([reference[q]["floor"] for q in QUANTITIES]),
            "1",
            "relative L2 norm of the standard error of the reference mean",
        ),
        **_trajectory_vars(rows, reference, units),
        **_crn_vars(crn),
    }
    return xr.Dataset(data, coords=_coords(plan, rows), attrs=_attrs(plan, rows[-1]))


def _trajectory_vars(rows, reference, units) -> dict:
    data = {}
    for q in QUANTITIES:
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
        "quantity": ("quantity", list(QUANTITIES), {"long_name": "trajectory compared"}),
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


# --- the report -----------------------------------------------------------------------------


def _percent(x) -> str:
    return f"{100 * float(x):.3g} %"


def _seconds(x) -> str:
    return f"{float(x):.3g}"


def _knob_rows(ds: xr.Dataset, knob: str) -> list[int]:
    return [i for i in range(ds.sizes["setting"]) if ds["knob"].values[i] == knob]


def _error_cell(ds: xr.Dataset, i: int, j: int) -> str:
    cell = (
        f"{_percent(ds['error_mean'][i, j])} [{100 * float(ds['error_ci_low'][i, j]):.3g}, "
        f"{100 * float(ds['error_ci_high'][i, j]):.3g}]"
    )
    return cell if ds["resolvable"][i, j] else cell + " n.r."


def _bias_cell(ds: xr.Dataset, i: int, j: int) -> str:
    cell = _percent(ds["bias"][i, j])
    return cell if ds["bias_resolvable"][i, j] else cell + " n.r."


def _resolved_cell(ds: xr.Dataset, i: int) -> str:
    names = [SHORT_NAMES[q] for j, q in enumerate(QUANTITIES) if ds["resolvable"][i, j]]
    return ", ".join(names) or "none"


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    return [
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
        *("| " + " | ".join(row) + " |" for row in rows),
    ]


def _error_table(ds: xr.Dataset) -> list[str]:
    header = ["knob", "value", "time min (s)", "time median (s)"]
    for q in QUANTITIES:
        header += [f"{SHORT_NAMES[q]} error [95 % CI]", f"{SHORT_NAMES[q]} bias"]
    header.append("resolvable")
    rows = []
    for i in range(ds.sizes["setting"]):
        row = [
            str(ds["knob"].values[i]),
            str(ds["value_label"].values[i]),
            _seconds(ds["wall_time_min"][i]),
            _seconds(ds["wall_time_median"][i]),
        ]
        for j in range(len(QUANTITIES)):
            row += [_error_cell(ds, i, j), _bias_cell(ds, i, j)]
        rows.append([*row, _resolved_cell(ds, i)])
    return _table(header, rows)


def _reference_lines(ds: xr.Dataset) -> list[str]:
    knobs = ds.attrs["knobs"].split()
    settings = ", ".join(f"{k} = {ds.attrs[f'reference_{k}']:g}" for k in knobs)
    floors = ", ".join(
        f"{SHORT_NAMES[q]} {_percent(ds['noise_floor'][j])}" for j, q in enumerate(QUANTITIES)
    )
    first, last = ds.attrs["seeds"], ds.attrs["seeds"] + ds.attrs["reference_seeds"] - 1
    lines = [
        f"Reference: {settings}; the mean of {ds.attrs['reference_seeds']} runs (campaign seed "
        f"{ds.attrs['campaign_seed']}, replicates {first}-{last}, independent of the "
        f"runs it is compared with).",
        "",
        f"Noise floor (relative L2 norm of the standard error of the reference mean): {floors}.",
        "",
        _floor_check(ds),
        "",
        f"Knobs swept: {', '.join(knobs)}; not swept (do not matter to this scene): "
        f"{ds.attrs['knobs_not_swept']}.  Note: {ds.attrs['radial_discretisation']}.",
    ]
    return lines


def _floor_check(ds: xr.Dataset) -> str:
    """Does the noise floor lie well below the errors it is used to measure?"""
    knob_settings = ds["knob"] != COMBINATION
    resolved = int(ds["resolvable"].where(knob_settings, 0).sum())
    total = int(knob_settings.sum()) * len(QUANTITIES)
    largest = ds["error_mean"].where(knob_settings).max("setting")
    ratios = ", ".join(
        f"{SHORT_NAMES[q]} {float(largest[j] / ds['noise_floor'][j]):.3g}"
        for j, q in enumerate(QUANTITIES)
    )
    text = (
        f"Check: the largest error of each quantity is this many noise floors: {ratios}; "
        f"{resolved} of {total} errors are resolvable (CI above {RESOLUTION:g} floors; the "
        f"others are marked n.r.)."
    )
    if float(ds["noise_floor"].max()) * RESOLUTION >= TOLERANCE:
        text += (
            f"  WARNING: {RESOLUTION:g} noise floors exceed the {_percent(TOLERANCE)} "
            "tolerance: the reference is too noisy to certify it; raise --seeds."
        )
    return text


def _under_tolerance(ds: xr.Dataset, i: int) -> bool:
    return bool((ds["error_ci_high"][i] < TOLERANCE).all())


def _recommendation_lines(ds: xr.Dataset) -> list[str]:
    combinations = _knob_rows(ds, COMBINATION)
    lines = [
        f"Per knob, the others at the reference: the cheapest value (by minimum time) whose "
        f"every error CI lies under {_percent(TOLERANCE)}:",
        "",
    ]
    for knob in ds.attrs["knobs"].split():
        first = float(ds[knob][combinations[0]])
        row = next(i for i in _knob_rows(ds, knob) if float(ds["value"][i]) == first)
        note = (
            ""
            if _under_tolerance(ds, row)
            else f" (none is under {_percent(TOLERANCE)}: the finest)"
        )
        lines.append(f"- {knob}: {first:g}{note}")
    lines += [
        "",
        "The errors of several knobs add up, so the combination is measured too; while "
        "it exceeds the tolerance, the knob with the largest error at its chosen value is "
        "refined by one step:",
        "",
    ]
    for i in combinations:
        errors = "; ".join(
            f"{SHORT_NAMES[q]} {_error_cell(ds, i, j)}" for j, q in enumerate(QUANTITIES)
        )
        verdict = "under" if _under_tolerance(ds, i) else "not under"
        lines.append(
            f"- {ds['value_label'].values[i]}: {_seconds(ds['wall_time_min'][i])} s per "
            f"run (minimum; median {_seconds(ds['wall_time_median'][i])} s); errors: "
            f"{errors}; {verdict} {_percent(TOLERANCE)}"
        )
    last = combinations[-1]
    verdict = (
        ""
        if ds.attrs["recommended_under_tolerance"]
        else (f" (no combination studied is under {_percent(TOLERANCE)}: the finest)")
    )
    lines += [
        "",
        f"Recommended: {ds['value_label'].values[last]}{verdict}.  These errors are "
        "measured against the reference; its own systematic error is estimated below.",
    ]
    return lines


def _reference_bias_lines(ds: xr.Dataset) -> list[str]:
    estimate = ds["reference_bias_estimate"]
    lines = [
        "Systematic error of the reference itself, by Richardson extrapolation from the "
        "two finest values of each knob (bias ~ catch_probability^1 and ~ 1/particles; "
        "n.r.: the second-finest value's bias is not resolvable, nothing to extrapolate):",
        "",
    ]
    for k, knob in enumerate(estimate["swept_knob"].values):
        values = ", ".join(
            f"{SHORT_NAMES[q]} "
            + ("n.r." if np.isnan(estimate[k, j]) else _percent(estimate[k, j]))
            for j, q in enumerate(QUANTITIES)
        )
        lines.append(f"- {knob}: {values}")
    return lines


def _crn_lines(ds: xr.Dataset) -> list[str]:
    header = [
        "velocities (m/s)",
        "d50 difference, mean (µm)",
        "spread, common (µm)",
        "spread, independent (µm)",
        "ratio independent/common",
    ]
    rows = []
    for k in range(ds.sizes["pair"]):
        spread = ds["d50_difference_spread"][k] * 1e6
        rows.append(
            [
                f"{float(ds['velocity_low'][k]):.3g} -> {float(ds['velocity_high'][k]):.3g}",
                f"{float(ds['d50_difference'][k, 0]) * 1e6:.3g}",
                f"{float(spread[0]):.3g}",
                f"{float(spread[1]):.3g}",
                f"{float(ds['crn_spread_ratio'][k]):.3g}",
            ]
        )
    return [
        f"Spread across {ds.attrs['crn_seeds']} seeds of the d50 difference between adjacent "
        "impact velocities (RMS over time of its standard deviation), at the scene's own "
        f"numerics ({ds.attrs['scene_numerics']}), with common "
        "random numbers (every velocity sees the streams of its seed) and without.",
        "",
        *_table(header, rows),
        "",
        f"Overall ratio (RMS over the pairs): {float(ds['crn_spread_ratio_overall']):.3g}.",
    ]


def markdown(ds: xr.Dataset) -> str:
    lines = [
        f"# Accuracy and cost: {ds.attrs['campaign']}, {ds.attrs['scene_label'] or 'scene'}",
        "",
        f"Scene {ds.attrs['scene_id']}; {ds.sizes['time']} output times up to "
        f"{float(ds['time'][-1]) / 3600:.3g} h; model {ds.attrs['model_version']}.",
        "",
        *_reference_lines(ds),
        "",
        "## Errors and cost",
        "",
        f"Each knob varied with the others at the reference; {ds.attrs['seeds']} seeds per "
        "setting.  Error: relative L2 norm over time, ||y - y_ref|| / ||y_ref||, mean over the "
        "seeds [95 % confidence interval].  Bias: the same norm for the seed-mean trajectory.  "
        "Time: wall time of one run after one warm-up (minimum and median over the seeds; the "
        "recommendation and the figure use the minimum, the least disturbed by other load).  "
        f"n.r.: not resolvable above the noise floor (error CI below {RESOLUTION:g} floors, or "
        f"bias below {RESOLUTION:g} times its noise).",
        "",
        *_error_table(ds),
        "",
        f"## Cheapest settings under {_percent(TOLERANCE)}",
        "",
        *_recommendation_lines(ds),
        "",
        *_reference_bias_lines(ds),
        "",
        "## Common random numbers",
        "",
        *_crn_lines(ds),
        "",
        f"Study: {ds.attrs['engine_runs']} engine runs in {ds.attrs['study_wall_time_s']:.0f} s "
        f"({ds.attrs.get('machine', 'machine not recorded')}).",
    ]
    return "\n".join(lines) + "\n"


def figure(ds: xr.Dataset):
    """Work-precision plot: error against minimum wall time, one panel per quantity."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.0 * len(QUANTITIES), 4.4), layout="constrained")
    axes = fig.subplots(1, len(QUANTITIES), squeeze=False).ravel()
    for j, (ax, q) in enumerate(zip(axes, QUANTITIES, strict=True)):
        for knob in ds.attrs["knobs"].split():
            _knob_curve(ax, ds, knob, j)
        _combination_points(ax, ds, j)
        ax.axhline(
            float(ds["noise_floor"][j]),
            color="grey",
            linestyle="--",
            label="Monte Carlo noise floor (reference)",
        )
        _log_axes(ax)
        ax.set_xlabel("wall time per run, minimum over the seeds (s)")
        ax.set_ylabel(f"relative L2 error of {q}")
        ax.set_title(SHORT_NAMES[q])
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(
        handles, labels, loc="outside lower center", ncols=min(len(labels), 4), fontsize="small"
    )
    fig.suptitle(
        f"Work-precision: {ds.attrs['campaign']}, {ds.attrs['scene_label']} "
        "(hollow: not resolvable)"
    )
    return fig


def _log_axes(ax) -> None:
    from matplotlib.ticker import FuncFormatter, LogLocator

    ax.set_xscale("log")
    ax.set_yscale("log")
    for axis, limits in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        axis.set_major_locator(LogLocator(subs=_labelled_digits(*limits)))
        axis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
        axis.set_minor_formatter(FuncFormatter(lambda value, _: ""))
    ax.grid(alpha=0.3, which="both")


def _labelled_digits(low: float, high: float) -> tuple[float, ...]:
    """Leading digits to label on a log axis: more of them the fewer decades it spans."""
    decades = math.log10(high / low)
    if decades < 1.0:
        return (1.0, 2.0, 3.0, 5.0, 7.0)
    return (1.0, 2.0, 5.0) if decades < 2.5 else (1.0,)


def _knob_curve(ax, ds: xr.Dataset, knob: str, j: int) -> None:
    rows = _knob_rows(ds, knob)
    x = ds["wall_time_min"].values[rows]
    y = ds["error_mean"].values[rows, j]
    low, high = ds["error_ci_low"].values[rows, j], ds["error_ci_high"].values[rows, j]
    # a CI reaching zero cannot be drawn on a log axis: cut its bar at a tenth of the error
    yerr = np.array([y - np.maximum(low, 0.1 * y), high - y])
    line = ax.errorbar(x, y, yerr=yerr, marker="none", label=knob, capsize=2)[0]
    resolved = ds["resolvable"].values[rows, j].astype(bool)
    ax.scatter(x[resolved], y[resolved], color=line.get_color(), zorder=3)
    ax.scatter(
        x[~resolved], y[~resolved], facecolors="white", edgecolors=line.get_color(), zorder=3
    )
    for xi, yi, text in zip(x, y, ds["value_label"].values[rows], strict=True):
        ax.annotate(
            str(text), (xi, yi), textcoords="offset points", xytext=(4, 4), fontsize="x-small"
        )
    exponent = next((k.guide_exponent for k in KNOBS if k.name == knob), None)
    if exponent is not None:
        values = ds["value"].values[rows]
        ax.plot(
            x,
            y[0] * (values / values[0]) ** exponent,
            color=line.get_color(),
            linestyle=":",
            label=f"{knob}^{exponent:g} guide",
        )


def _combination_points(ax, ds: xr.Dataset, j: int) -> None:
    """The combinations tried (crosses) and the recommended one, the last (a star)."""
    *rejected, last = _knob_rows(ds, COMBINATION)
    if rejected:
        ax.scatter(
            ds["wall_time_min"].values[rejected],
            ds["error_mean"].values[rejected, j],
            marker="x",
            color="black",
            zorder=4,
            label="combination over the tolerance",
        )
    ax.scatter(
        [float(ds["wall_time_min"][last])],
        [float(ds["error_mean"][last, j])],
        marker="*",
        s=120,
        color="black",
        zorder=4,
        label=f"recommended ({ds['value_label'].values[last]})",
    )


def write_outputs(ds: xr.Dataset, out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "accuracy.nc", out / "accuracy.md", out / "accuracy.png"]
    write_netcdf(ds, paths[0])
    paths[1].write_text(markdown(ds), encoding="utf-8")
    figure(ds).savefig(paths[2], dpi=120)
    return paths
