"""Small campaigns written and loaded for the tests of execution, the store and the CLI.

`make_campaign` writes a campaign file and loads it; the scenes are tiny (32 particles,
5 minutes of milling) so that runs are quick.
"""

import json
from pathlib import Path

from model.engine import run_scene
from sweep.campaign import Campaign, load_campaign

BASE = {
    "milling_time": "5 min",
    "output_interval": "1 min",
    "numerics": {"particles": 32},
    "powder": [{"material": "Cu", "particle_radius": "25 um"}],
}

VELOCITY_BY_RADIUS = {
    "mill.impact_velocity": ["2 m/s", "4 m/s"],
    "powder.Cu.particle_radius": ["25 um", "50 um"],
}


def make_campaign(
    folder: Path,
    sweep: dict[str, list],
    *,
    name="tiny",
    base=None,
    replicates=1,
    zipped=False,
    seed=1,
) -> Campaign:
    """Write folder/<name>.toml sweeping `sweep` (path -> values as written) and load it.

    Factorial, or every axis in one [[sweep.together]] table if `zipped`; an `effects`
    value is written '+'-joined ("deformation+hardening").
    """
    sweep = {
        path: [v.split("+") if path == "effects" else v for v in values]
        for path, values in sweep.items()
    }
    lines = [
        "[campaign]",
        f"name = {json.dumps(name)}",
        f"seed = {seed}",
        f"replicates = {replicates}",
        "",
        *_toml_tables("scene", base or BASE),
    ]
    if sweep:
        lines += ["[[sweep.together]]" if zipped else "[sweep]"]
        lines += [f"{json.dumps(path)} = {json.dumps(values)}" for path, values in sweep.items()]
    path = Path(folder) / f"{name}.toml"
    path.write_text("\n".join(lines) + "\n")
    return load_campaign(path)


def _toml_tables(name: str, table: dict) -> list[str]:
    """A table of scalars, sub-tables and arrays of tables (the [scene] shape) as TOML."""

    def is_table_array(value):
        return isinstance(value, list) and bool(value) and isinstance(value[0], dict)

    lines = [f"[{name}]"]
    lines += [
        f"{key} = {json.dumps(value)}"
        for key, value in table.items()
        if not isinstance(value, dict) and not is_table_array(value)
    ]
    for key, value in table.items():
        if isinstance(value, dict):
            lines += _toml_tables(f"{name}.{key}", value)
        elif is_table_array(value):
            for item in value:
                lines += [f"[[{name}.{key}]]", *(f"{k} = {json.dumps(v)}" for k, v in item.items())]
    return lines


FAILING_RADIUS = 50e-6


def fail_on_large_particles(scene, stop=None):
    """Test runner: the engine, except that scenes of 50 um particles raise."""
    if scene.powder[0].particle_radius == FAILING_RADIUS:
        raise RuntimeError("injected failure")
    return run_scene(scene, stop)
