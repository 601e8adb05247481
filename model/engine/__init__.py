"""The milling-time engine: a powder population carried impact by impact."""

from model.engine.engine import Engine, run_scene

__all__ = ["Engine", "run_scene"]
