"""`masweep run`, `status`, `show` and `plot`.

Exit codes: 0 success; 1 some scene failed; 2 bad input (campaign file, options, output
folder, unreachable scheduler), reported in one line without a traceback; 130 interrupted.
"""

import time
from pathlib import Path
from typing import Annotated, NoReturn

import numpy as np
import typer
from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from sweep import execute, store
from sweep.app import app
from sweep.commands.campaign import CampaignFile, load_or_exit
from sweep.store import HEADLINE, SceneSummary


def fail(message: str, code: int = 2) -> NoReturn:
    typer.echo(message, err=True)
    raise typer.Exit(code)


# --- run ----------------------------------------------------------------------------------


class ProgressBar(execute.RunObserver):
    """Scenes done, failed and left, with an estimate of the time left (on stderr)."""

    def __init__(self):
        self.progress = Progress(
            TextColumn("[bold]scenes"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn(
                "done {task.fields[done]}  failed {task.fields[failed]}  left {task.fields[left]}"
            ),
            TimeElapsedColumn(),
            TextColumn("eta"),
            TimeRemainingColumn(),
            console=Console(stderr=True),
        )
        self.task = None

    def started(self, total: int, reused: int) -> None:
        self.progress.start()
        self.task = self.progress.add_task(
            "scenes", total=total, completed=reused, done=reused, failed=0, left=total - reused
        )

    def scene_finished(self, summary: SceneSummary) -> None:
        fields = self.progress.tasks[self.task].fields
        key = "done" if summary.status == "done" else "failed"
        self.progress.update(
            self.task, advance=1, **{key: fields[key] + 1, "left": fields["left"] - 1}
        )

    def stop(self) -> None:
        self.progress.stop()


@app.command()
def run(
    campaign_file: CampaignFile,
    out: Annotated[
        Path, typer.Option(help="Results folder; the campaign goes to OUT/<name>.")
    ] = Path("results"),
    scheduler: Annotated[
        str,
        typer.Option(
            help="synchronous, threads, processes (a local pool) or tcp://host:port of a running "
            "dask.distributed scheduler."
        ),
    ] = execute.DEFAULT_SCHEDULER,
    workers: Annotated[
        int | None, typer.Option(help="Workers of the local pool (default: all cores).", min=1)
    ] = None,
    fresh: Annotated[bool, typer.Option("--fresh", help="Recompute every scene.")] = False,
) -> None:
    """Run every scene of a campaign (resuming a previous run) and combine the results."""
    campaign = load_or_exit(campaign_file)  # validates everything before anything is created
    try:
        execute.parse_scheduler(scheduler)
        execute.check_workers(workers)
    except execute.SchedulerError as exc:
        fail(str(exc))
    if out.exists() and not out.is_dir():
        fail(f"--out {out}: exists and is not a folder")
    bar = ProgressBar()
    start = time.perf_counter()
    try:
        report = execute.run_campaign(
            campaign, out, scheduler=scheduler, workers=workers, fresh=fresh, observer=bar
        )
    except (execute.SchedulerError, store.StoreBusy) as exc:
        fail(str(exc))
    except KeyboardInterrupt:
        fail("interrupted: finished scenes are kept; run the same command again to resume", 130)
    finally:
        bar.stop()
    print_report(report, time.perf_counter() - start)
    raise typer.Exit(1 if report.failed else 0)


def print_report(report: execute.RunReport, wall_time: float) -> None:
    campaign = report.campaign
    total = len(store.unique_ids(campaign))
    computed_done = sum(
        report.summaries[i].status == "done" for i in report.computed if i in report.summaries
    )
    typer.echo(
        f"{campaign.name}: {total} scenes, {len(report.done)} done ({computed_done} computed, "
        f"{len(report.reused)} reused), {len(report.failed)} failed in "
        f"{wall_time:.1f} s; results in {report.store.root}"
    )
    entries = {e.id: e for e in campaign.scenes}
    for summary in report.failed:
        typer.echo(
            f"  failed {summary.id} ({store.describe_entry(campaign, entries[summary.id])}):"
            f" {summary.error}"
        )
    if report.failed:
        typer.echo(f"  tracebacks in {report.store.log_path}")
    exits = report.domain_exits()
    if exits:
        typer.echo("Scenes that left the model's domain:")
    for entry, summary in exits:
        typer.echo(f"  {entry.id} ({store.describe_entry(campaign, entry)})")
        for counter in summary.domain_exits:
            typer.echo(f"    {counter.name} = {counter.value}: {counter.long_name}")


# --- status -------------------------------------------------------------------------------


@app.command()
def status(
    folder: Annotated[
        Path,
        typer.Argument(
            help="A campaign's results folder, OUT/<campaign>.", exists=True, file_okay=False
        ),
    ],
) -> None:
    """Count a campaign's scenes done, failed and pending, and list the failures."""
    if not (folder / "index.csv").exists():
        fail(f"{folder}: no index.csv here; give the folder OUT/<campaign> of a run")
    rows = store.read_index(folder)
    counts = {
        state: sum(row["status"] == state for row in rows)
        for state in ("done", "failed", "pending")
    }
    typer.echo(
        f"{folder.name}: {len(rows)} scenes: " + ", ".join(f"{n} {s}" for s, n in counts.items())
    )
    for row in rows:
        if row["status"] == "failed":
            labels = ", ".join(f"{k[:-6]}={v}" for k, v in row.items() if k.endswith("_label"))
            typer.echo(f"  failed {row['id']} ({labels}): {row['error']}")


# --- show ---------------------------------------------------------------------------------


def open_file(path: Path):
    try:
        return store.load_netcdf(path)
    except Exception as exc:  # whatever netCDF4 raises for a file it cannot read
        fail(f"{path}: cannot read as netCDF: {exc}".splitlines()[0])


@app.command()
def show(
    file: Annotated[
        Path, typer.Argument(help="A scene or campaign netCDF file.", exists=True, dir_okay=False)
    ],
) -> None:
    """Summarise a scene or campaign file: dimensions, variables, final values and validity."""
    ds = open_file(file)
    kind = (
        f"campaign {ds.attrs['campaign']}"
        if "campaign" in ds.attrs
        else f"scene {ds.attrs.get('scene_id', '?')}"
    )
    lines = [
        f"{file}: {kind} (model {ds.attrs.get('model_version', '?')})",
        "Dimensions: " + ", ".join(f"{d}={n}" for d, n in ds.sizes.items()),
        "Coordinates:",
        *map(describe_variable, ds.coords.values()),
        "Variables:",
        *map(describe_variable, ds.data_vars.values()),
        "Final values:",
        *final_lines(ds),
        "Validity:",
        *validity_lines(ds),
    ]
    typer.echo("\n".join(lines))


def describe_variable(var) -> str:
    units = f" [{var.attrs['units']}]" if "units" in var.attrs else ""
    return f"  {var.name} ({', '.join(var.dims)}){units}: {var.attrs.get('long_name', '')}"


def scene_points(ds) -> list[tuple[str, dict]]:
    """(name, selection) of every scene of a campaign file; one unnamed point for a scene."""
    dims = [d for d in ds.dims if d not in store.ENGINE_DIMS]
    if not dims:
        return [("", {})]
    points = []
    for index in np.ndindex(*(ds.sizes[d] for d in dims)):
        selection = dict(zip(dims, index, strict=True))
        labels = ", ".join(f"{d}={_label(ds, d, i)}" for d, i in selection.items())
        points.append((f"{ds['scene_id'].isel(selection).values} ({labels})", selection))
    return points


def _label(ds, dim: str, i: int) -> str:
    name = f"{dim}_label"
    return str(ds[name].values[i]) if name in ds.coords else str(ds[dim].values[i])


def final_lines(ds) -> list[str]:
    finals = {name: store.final(ds[name]) for name in HEADLINE if name in ds}
    lines = []
    for point, selection in scene_points(ds):
        values = ", ".join(
            f"{name} = {float(final.isel(selection)):.4g}{_units(final)}"
            for name, final in finals.items()
        )
        lines.append(f"  {point}: {values}" if point else f"  {values}")
    return lines


def _units(var) -> str:
    units = var.attrs.get("units", "1")
    return "" if units == "1" else f" {units}"


def validity_lines(ds) -> list[str]:
    """Each counter with its kind and final value (for a campaign: the largest over the
    scenes), then, for a campaign, each scene's counters above zero."""
    counters = [n for n in ds.data_vars if n.startswith("validity_")]
    finals = {name: store.final(ds[name]) for name in counters}
    points = scene_points(ds)
    largest = " (largest over the scenes)" if len(points) > 1 else ""
    lines = [
        f"  {name} [{ds[name].attrs.get('validity_kind', '?')}]: final "
        f"{float(finals[name].max()):g}{largest}; {ds[name].attrs.get('long_name', '')}"
        for name in counters
    ]
    if len(points) == 1:
        return lines
    lines.append("  per scene, the counters above zero:")
    for point, selection in points:
        raised = [
            f"{name} = {value:g} [{ds[name].attrs.get('validity_kind', '?')}]"
            for name in counters
            if (value := float(finals[name].isel(selection))) > 0
        ]
        if raised:
            lines.append(f"    {point}: {'; '.join(raised)}")
    if not lines[-1].startswith("    "):
        lines.append("    none")
    return lines


# --- plot ---------------------------------------------------------------------------------


@app.command()
def plot(
    file: Annotated[
        Path, typer.Argument(help="A scene or campaign netCDF file.", exists=True, dir_okay=False)
    ],
    out: Annotated[
        Path | None, typer.Option(help="Folder for the PNG files (default: the file's folder).")
    ] = None,
) -> None:
    """PNG figures of d50, hardness and shape factor against time, faceted by the sweep axes.

    One panel per value of the first axis, one line per value of the second; further axes
    at their first value; replicates averaged.  With two axes, also a map of the final d50.
    """
    import matplotlib

    matplotlib.use("Agg")
    from sweep import plotting

    ds = open_file(file)
    for path in plotting.write_figures(ds, out or file.parent, file.stem):
        typer.echo(str(path))
