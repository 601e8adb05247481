"""Entry point of the `masweep` console script: the app with every command registered."""

from sweep.app import app
from sweep.commands import accuracy, campaign, collision, run  # noqa: F401  (importing registers commands)

__all__ = ["app"]

if __name__ == "__main__":
    app()
