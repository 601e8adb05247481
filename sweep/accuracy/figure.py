"""accuracy.png: error against wall time, one panel per quantity."""

import math

import numpy as np
import xarray as xr

from sweep.accuracy.plan import COMBINATION, KNOBS, short_name
from sweep.accuracy.statistics import knob_rows


def figure(ds: xr.Dataset):
    """Work-precision plot: error against minimum wall time, one panel per quantity."""
    from matplotlib.figure import Figure

    quantities = [str(q) for q in ds["quantity"].values]
    fig = Figure(figsize=(5.0 * len(quantities), 4.4), layout="constrained")
    axes = fig.subplots(1, len(quantities), squeeze=False).ravel()
    for j, (ax, q) in enumerate(zip(axes, quantities, strict=True)):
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
        ax.set_title(short_name(q))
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
    rows = knob_rows(ds, knob)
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
    *rejected, last = knob_rows(ds, COMBINATION)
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
