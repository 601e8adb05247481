"""The four files every study writes: STEM.json, STEM.nc, STEM.md and STEM.png, atomically."""

import json
from pathlib import Path

import xarray as xr
from matplotlib.figure import Figure

from sweep.store import write_atomically, write_netcdf


def write_report(
    folder: Path, stem: str, summary: dict, ds: xr.Dataset, markdown: str, figure: Figure
) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    paths = [folder / f"{stem}.{suffix}" for suffix in ("json", "nc", "md", "png")]
    text = json.dumps(summary, indent=2) + "\n"
    write_atomically(paths[0], lambda p: p.write_text(text, encoding="utf-8"))
    write_netcdf(ds, paths[1])
    write_atomically(paths[2], lambda p: p.write_text(markdown, encoding="utf-8"))
    write_atomically(paths[3], lambda p: figure.savefig(p, dpi=110, format="png"))
    return paths
