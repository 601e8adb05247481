"""Entry point of the `masweep` console script: the app with every command registered."""

from sweep.app import app
from sweep.commands import collision  # noqa: F401  (registers its command)

__all__ = ["app"]

if __name__ == "__main__":
    app()
