"""`masweep collision`: the single-collision calculator (Section III and Appendix A)."""

from sweep.app import app


@app.command()
def collision() -> None:
    """Placeholder; implemented with the foundation issue."""
    raise SystemExit("not implemented yet")
