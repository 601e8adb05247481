"""Scenes for the tests: one builder, in the shape of a campaign's [scene] table, checked by
build_scene, and the powders the tests share."""

from model.config.scene import DEFAULT_EFFECTS, build_scene
from model.effects import EFFECTS
from model.engine import Engine


def species(material: str, radius: str, fraction: float | None = None, **overrides) -> dict:
    """One [[scene.powder]] table."""
    table = {"material": material, "particle_radius": radius, **overrides}
    if fraction is not None:
        table["volume_fraction"] = fraction
    return table


CU = species("Cu", "25 um")
CU_NB = (species("Cu", "25 um", 0.7), species("Nb", "20 um", 0.3))
NI_Y2O3 = (species("Ni", "25 um", 0.98), species("Y2O3", "5 um", 0.02))
ALL_EFFECTS = tuple(EFFECTS)
CU_VOCE = species("Cu", "25 um", hardness_law="voce")
#: A process control agent table ([scene.pca]) for scenes with effect `pca`.
STEARIC_ACID = {"agent": "stearic-acid", "amount": "1 wt%"}

#: The paper's Table A1 collision as a mill table, the conditions most tests are set in.
#: The shaker preset derives its impact velocity, collision frequency and coating from its
#: knobs (1/2 in balls); these set the Table A1 scene directly instead: 4.8 mm balls at
#: 3.9 m/s through a 100 um coating, every impact at that speed, at the 4000 collisions a
#: second that about 220 such balls (10:1 on 10 g) make at 17.7 Hz, two per ball per cycle.
TABLE_A1_MILL = {
    "ball_radius": "2.4 mm",
    "impact_velocity": "3.9 m/s",
    "impact_velocity_distribution": "fixed",
    "coating_thickness": "100 um",
    "collision_frequency": "4000 1/s",
}


def scene(
    *powder: dict,
    time: str,
    interval: str | None = None,
    effects=DEFAULT_EFFECTS,
    particles: int = 64,
    seed: int = 1,
    atmosphere: str = "argon",
    mill=None,
    numerics=None,
    physics=None,
    base_mill=TABLE_A1_MILL,
    pca=None,
):
    """A scene of the given species (default one of Cu, 25 um) milled for `time`, in the
    Table A1 mill unless `base_mill` says otherwise ({}: the preset's own kinematics)."""
    spec = {
        "milling_time": time,
        "effects": list(effects),
        "atmosphere": atmosphere,
        "mill": {**base_mill, **(mill or {})},
        "powder": list(powder or (CU,)),
        "numerics": {"particles": particles, **(numerics or {})},
        "physics": dict(physics or {}),
    }
    if interval is not None:
        spec["output_interval"] = interval
    if pca is None and "pca" in effects:
        pca = STEARIC_ACID  # the effect needs an agent: the commonest
    if pca is not None:
        spec["pca"] = dict(pca)
    return build_scene(spec, seed=seed)


def milled_scene(spec: dict, impacts: float, outputs: int):
    """The scene of a campaign-shaped `spec` milled for `impacts` initial impact intervals, in
    `outputs` records (seeded by `outputs`)."""
    # Every drawn value is inside its field's range, so build_scene must accept the scene:
    # a ParameterError here is a bug of the validation (or of the strategy), not filtered.
    engine = Engine(build_scene({**spec, "milling_time": "1 s"}))
    milling_time = impacts / float(engine.catch_rate(engine.coating_hardness()))
    return build_scene(
        {
            **spec,
            "milling_time": f"{milling_time!r} s",
            "output_interval": f"{milling_time / outputs!r} s",
        },
        seed=outputs,
    )
