"""accuracy.md: the study's results as a readable report."""

from pathlib import Path

import numpy as np
import xarray as xr

from sweep.accuracy.figure import figure
from sweep.accuracy.plan import COMBINATION, RESOLUTION, TOLERANCE, short_name
from sweep.accuracy.statistics import knob_rows
from sweep.markdown import table
from sweep.store import write_atomically, write_netcdf

# --- the report -----------------------------------------------------------------------------


def _percent(x) -> str:
    return f"{100 * float(x):.3g} %"


def _seconds(x) -> str:
    return f"{float(x):.3g}"


def _text(value) -> str:
    """A knob's value: a number in %g, a category as it is."""
    return value if isinstance(value, str) else f"{float(value):g}"


def _error_cell(ds: xr.Dataset, i: int, j: int) -> str:
    cell = (
        f"{_percent(ds['error_mean'][i, j])} [{100 * float(ds['error_ci_low'][i, j]):.3g}, "
        f"{100 * float(ds['error_ci_high'][i, j]):.3g}]"
    )
    return cell if ds["resolvable"][i, j] else cell + " n.r."


def _bias_cell(ds: xr.Dataset, i: int, j: int) -> str:
    cell = _percent(ds["bias"][i, j])
    return cell if ds["bias_resolvable"][i, j] else cell + " n.r."


def _quantities(ds: xr.Dataset) -> list[str]:
    return [str(q) for q in ds["quantity"].values]


def _resolved_cell(ds: xr.Dataset, i: int) -> str:
    names = [short_name(q) for j, q in enumerate(_quantities(ds)) if ds["resolvable"][i, j]]
    return ", ".join(names) or "none"


def _errortable(ds: xr.Dataset) -> list[str]:
    header = ["knob", "value", "time min (s)", "time median (s)"]
    for q in _quantities(ds):
        header += [f"{short_name(q)} error [95 % CI]", f"{short_name(q)} bias"]
    header.append("resolvable")
    rows = []
    for i in range(ds.sizes["setting"]):
        row = [
            str(ds["knob"].values[i]),
            str(ds["value_label"].values[i]),
            _seconds(ds["wall_time_min"][i]),
            _seconds(ds["wall_time_median"][i]),
        ]
        for j in range(ds.sizes["quantity"]):
            row += [_error_cell(ds, i, j), _bias_cell(ds, i, j)]
        rows.append([*row, _resolved_cell(ds, i)])
    return table(header, rows)


def _reference_lines(ds: xr.Dataset) -> list[str]:
    knobs = ds.attrs["knobs"].split()
    settings = ", ".join(f"{k} = {_text(ds.attrs[f'reference_{k}'])}" for k in knobs)
    floors = ", ".join(
        f"{short_name(q)} {_percent(ds['noise_floor'][j])}" for j, q in enumerate(_quantities(ds))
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
    total = int(knob_settings.sum()) * ds.sizes["quantity"]
    largest = ds["error_mean"].where(knob_settings).max("setting")
    ratios = ", ".join(
        f"{short_name(q)} {float(largest[j] / ds['noise_floor'][j]):.3g}"
        for j, q in enumerate(_quantities(ds))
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
    combinations = knob_rows(ds, COMBINATION)
    lines = [
        f"Per knob, the others at the reference: the cheapest value (by minimum time) whose "
        f"every error CI lies under {_percent(TOLERANCE)}:",
        "",
    ]
    for knob in ds.attrs["knobs"].split():
        first = ds[knob].values[combinations[0]]
        row = next(i for i in knob_rows(ds, knob) if ds[knob].values[i] == first)
        note = (
            ""
            if _under_tolerance(ds, row)
            else f" (none is under {_percent(TOLERANCE)}: the finest)"
        )
        lines.append(f"- {knob}: {_text(first)}{note}")
    lines += [
        "",
        "The errors of several knobs add up, so the combination is measured too; while "
        "it exceeds the tolerance, the knob with the largest error at its chosen value is "
        "refined by one step:",
        "",
    ]
    for i in combinations:
        errors = "; ".join(
            f"{short_name(q)} {_error_cell(ds, i, j)}" for j, q in enumerate(_quantities(ds))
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
            f"{short_name(q)} " + ("n.r." if np.isnan(estimate[k, j]) else _percent(estimate[k, j]))
            for j, q in enumerate(_quantities(ds))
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
        *table(header, rows),
        "",
        f"Overall ratio (RMS over the pairs): {float(ds['crn_spread_ratio_overall']):.3g}.",
    ]


def _shares_cell(ds: xr.Dataset, i: int, s: int, m: int) -> str:
    mean, low, high = (ds[f"shares_error_{k}"][i, s, m] for k in ("mean", "ci_low", "ci_high"))
    return f"{_percent(mean)} [{100 * float(low):.3g}, {100 * float(high):.3g}]"


def _compare(ds: xr.Dataset, s: int, m: int) -> str:
    """The equal-cost setting (last) against number shares (first): which error is lower,
    beyond the two confidence intervals."""
    low, high = ds["shares_error_ci_low"][:, s, m], ds["shares_error_ci_high"][:, s, m]
    if high[-1] < low[0]:
        return "lower with equal shares"
    if high[0] < low[-1]:
        return "higher with equal shares"
    return "not told apart (the intervals overlap)"


def _shares_lines(ds: xr.Dataset) -> list[str]:
    species = [str(s) for s in ds["species"].values]
    metrics = [str(m) for m in ds["error_metric"].values]
    header = [
        "species shares, particles",
        "particle-impacts",
        "time min (s)",
        "time median (s)",
        "at the start",
    ]
    header += [f"d50 {sp}: {m} error [95 % CI]" for sp in species for m in metrics]
    rows = []
    for i in range(ds.sizes["shares_setting"]):
        start = ", ".join(
            f"{sp} {int(ds['shares_initial_particles'][i, s])}" for s, sp in enumerate(species)
        )
        row = [
            str(ds["shares_setting"].values[i]),
            f"{float(ds['shares_particle_impacts'][i]):.3g}",
            _seconds(ds["shares_wall_time_min"][i]),
            _seconds(ds["shares_wall_time_median"][i]),
            start,
        ]
        rows.append(
            row
            + [_shares_cell(ds, i, s, m) for s in range(len(species)) for m in range(len(metrics))]
        )
    verdicts = [
        f"- d50 {sp}: {metric} error {_compare(ds, s, m)}"
        for s, sp in enumerate(species)
        for m, metric in enumerate(metrics)
    ]
    return [
        f"At the scene's own numerics ({ds.attrs['scene_numerics']}), {ds.sizes['shares_seed']} "
        "seeds each, against the reference: shares by number, equal shares at the same "
        "particles, and equal shares at the particles that do the work of shares by number "
        "(the count scaled by the ratio of particle-impacts, the engine's work, which the "
        "wall time follows without the noise of other load).  Errors of each species' d50, mean "
        "over the seeds [95 % CI]: l2, the relative L2 norm over time; max, the largest "
        "relative error over the output times; final, the relative error at the final time.  "
        "At the start: simulation particles of each species.",
        "",
        *table(header, rows),
        "",
        "Equal shares at equal cost against shares by number:",
        "",
        *verdicts,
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
        *_errortable(ds),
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
        *(
            ["## Species shares at equal cost", "", *_shares_lines(ds), ""]
            if "shares_setting" in ds.coords
            else []
        ),
        f"Study: {run_count(ds)} in {seconds(ds.attrs['study_wall_time_s'])} "
        f"({ds.attrs.get('machine', 'machine not recorded')}){_reused(ds)}.",
    ]
    return "\n".join(lines) + "\n"


def _reused(ds: xr.Dataset) -> str:
    """What a resumed study's time covers: only the runs the command made (study.Runner)."""
    computed, engine = ds.attrs.get("computed_runs"), ds.attrs["engine_runs"]
    if computed is None or computed == engine:
        return ""
    return (
        f"; this command ran {computed} of them and reused {engine - computed} stored runs, "
        "with the wall times measured when they ran"
    )


def run_count(ds: xr.Dataset) -> str:
    """'54 runs (46 of the engine; 8 repeated an earlier one)': the progress bar counts the
    runs asked for, the engine runs each distinct scene once."""
    requested, engine = ds.attrs.get("requested_runs"), ds.attrs["engine_runs"]
    if requested is None or requested == engine:
        return f"{engine} engine runs"
    return (
        f"{requested} runs ({engine} of the engine; {requested - engine} repeated an earlier one)"
    )


def seconds(value: float) -> str:
    return f"{value:.1f} s" if value < 10 else f"{value:.0f} s"


def write_outputs(ds: xr.Dataset, out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "accuracy.nc", out / "accuracy.md", out / "accuracy.png"]
    write_netcdf(ds, paths[0])
    text, drawn = markdown(ds), figure(ds)
    write_atomically(paths[1], lambda p: p.write_text(text, encoding="utf-8"))
    write_atomically(paths[2], lambda p: drawn.savefig(p, dpi=120, format="png"))
    return paths
