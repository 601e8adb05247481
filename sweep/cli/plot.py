"""`masweep plot`: PNG figures of a scene or campaign file."""

from pathlib import Path
from typing import Annotated

import typer

from sweep.cli.app import app
from sweep.cli.errors import fail, open_netcdf_or_exit
from sweep.store import HEADLINE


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

    ds = open_netcdf_or_exit(file)
    if not any(name in ds for name in HEADLINE):
        fail(f"{file}: holds none of {', '.join(HEADLINE)} to plot")
    for path in plotting.write_figures(ds, out or file.parent, file.stem):
        typer.echo(str(path))
