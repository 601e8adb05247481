"""A tiny Cu campaign for calibration tests, and measurements made by masweep at known values.

The scene is the default campaign's [scene] (campaigns/cu-spex.toml: the SPEX preset with
every impact at the mean velocity) with 256 particles and three hours of milling (fractures start
after about half an hour), so that a run takes a fraction of a second.  `measurements` writes a CSV of d50 and hardness_mean made
at other values of the constants, with another seed (the mean of several replicates: a
measurement sees the whole powder, not 256 particles) and added relative noise.
"""

from pathlib import Path

import numpy as np

from model.engine import run_scene
from sweep.campaign import base_scene, load_campaign

CAMPAIGN = """\
[campaign]
name = "{name}"
seed = 3

[scene]
milling_time = "{milling_time}"
output_interval = "15 min"
effects = ["deformation", "hardening", "welding", "fracture"]

[scene.mill]
preset = "spex-8000"
impact_velocity_distribution = "fixed"
{mill}
[[scene.powder]]
material = "Cu"
particle_radius = "25 um"
{powder}
[scene.numerics]
particles = {particles}
"""

DATA_SEED = 99  # the measurements' seed: not the campaign's
DATA_REPLICATES = 6


def write_campaign(
    folder: Path, name="tiny", milling_time="3 h", particles=256, hardness_law=None, mill=None
) -> Path:
    """The campaign file; `hardness_law` and `mill` (field: TOML value) override the preset."""
    path = Path(folder) / f"{name}.toml"
    law = f'hardness_law = "{hardness_law}"\n' if hardness_law else ""
    mill_lines = "".join(f"{key} = {value}\n" for key, value in (mill or {}).items())
    path.write_text(
        CAMPAIGN.format(
            name=name,
            milling_time=milling_time,
            particles=particles,
            mill=mill_lines,
            powder=law,
        )
    )
    return path


def measurements(
    campaign_path: Path,
    values: dict,
    path: Path,
    *,
    noise=0.03,
    settings=None,
    every=1,
    rng_seed=5,
    sd=False,
) -> Path:
    """Write d50 [um] and hardness_mean [GPa] at every `every`-th output time after 0."""
    campaign = load_campaign(campaign_path)
    scene = base_scene(campaign, {**(settings or {}), **values})
    runs = [
        run_scene(scene.with_random(seed=DATA_SEED, replicate=r)) for r in range(DATA_REPLICATES)
    ]
    times = runs[0]["time"].values
    d50 = np.mean([ds["d50"].values for ds in runs], axis=0)
    hardness = np.mean([ds["hardness_mean"].values for ds in runs], axis=0)
    rng = np.random.default_rng(rng_seed)
    header = "time [h], d50 [um], hardness_mean [GPa]" + (", d50_sd [um]" if sd else "")
    lines = [f"# made by masweep at {values}, seed {DATA_SEED}, {noise:.0%} noise", header]
    for i in range(1, len(times), every):
        d = d50[i] * 1e6 * (1 + noise * rng.standard_normal())
        h = hardness[i] / 1e9 * (1 + noise * rng.standard_normal())
        row = f"{times[i] / 3600:.6g}, {d:.6g}, {h:.6g}"
        lines.append(row + (f", {noise * d50[i] * 1e6:.4g}" if sd else ""))
    Path(path).write_text("\n".join(lines) + "\n")
    return Path(path)
