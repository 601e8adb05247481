"""The milling-time engine: a powder population carried impact by impact."""

from model.engine.engine import Engine, Stopped, run_scene

__all__ = ["Engine", "Stopped", "run_scene"]
