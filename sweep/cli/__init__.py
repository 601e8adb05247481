"""The `masweep` command line: the Typer app with every command registered.

One module per command (importing it registers the command on `app`); `errors` is how
every command reports bad input, `progress` the bar long commands show.
"""

from sweep.cli import (  # noqa: F401  (importing registers the commands)
    accuracy,
    calibrate,
    collision,
    effects,
    mill,
    plot,
    run,
    sensitivity,
    show,
    status,
    validate,
)
from sweep.cli.app import app

__all__ = ["app"]
