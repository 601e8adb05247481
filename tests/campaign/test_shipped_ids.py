"""The scene ids of every shipped campaign, pinned.

A scene's id is the hash of its resolved parameters and model.MODEL_VERSION
(Scene.digest), and a resumed campaign reuses every scene whose id is unchanged.  Moving
or reshaping code must not change an id.  A change of MODEL_VERSION (made whenever
results change) changes every id: then update the ids below deliberately, in the same
commit, from `masweep expand CAMPAIGN --json`.
"""

from pathlib import Path

import pytest

from model import MODEL_VERSION
from sweep.campaign import load_campaign

ROOT = Path(__file__).resolve().parents[2]

#: Computed at MODEL_VERSION below (0.6.2: layers at their bound to rounding no longer
#: count as reaching it again).
PINNED_VERSION = "0.6.2"
#: In the order `masweep expand` lists the scenes; whitespace-separated.
IDS = {
    "campaigns/al-pca.toml": """
        25f3b429923cdbc3 daaa24a4d4f24dbf 8a1f542eed83997a 577bece4e08a48d2
    """.split(),
    "campaigns/cu-nb-attritor.toml": """
        0124272f8f36af29 e6f8345a72f1591a 69cbed159221392b
    """.split(),
    "campaigns/cu-spex.toml": """
        124264f39be106e5 2f547aa980263e28 1d3f9513eb05521d 210a99d0dd3de217 3e414ecf49457caf
        e689c7a8f902d6c8 7040139513fc5442 b2df6d9e2dc9e7cd c20eb98f857dbb40 07bd623adf7200a3
        06487b89dcc1c0b0 46ee92c16f07537c 4a06a1cae18af11b 412dc10f9b05c912 81107e877c5e1f81
        6e10b69bcf3d0f9b 531a9f798549de6d 0d94a7f02042f592 02ab8639b0d0292f 28691a184b1c8626
        cb7e72ce56491d0e aa6f606fb0574ea7 9707c65990b5b265 2d8ad25d96d7ba7a e7814f75185f2e04
        accb5314238c425d 45148e2cded89a3c 383e3eee63592b56 358d5ca4662e126f 4363dea76c7bb6ab
        e2f900021e9ba080 191af54e373aff86 e352920cb262f13b 39e87f0b4ab68ce4 81cd88e9344cf60b
        a351b9067b3f39de 4d6f482c84dc0192 91016536f448c8b0 6c9fd8d58b9c5a97 3e7d18cfd34e3b8b
        57ca8d10a6dccef2 48087ab027be4fca fc64e663def79f06 cb13647d10394b5b b52164c708ea9072
        0dc6dec3c22cca22 41e8cfacea4ef89a 7048785b2349b48c c066eabffa92e9fa 05bf1c209fec4844
        63130d442306d2c4 ee5801d9496469dc d66975b5a9784ba7 9a020618d79223a7 44ae7beb97131e9d
        2a5a5a29be7a378d 0a15771ec8fd825f d4cee792a77994f8 f9fae314a2c97469 f3277fca25c5c793
        09ef216cf7b5b9d5 d94108ff7c50bb72 95db7ba4f63b876d 41da35ef29e0ea53 d83b62623f33a149
        babcfa3ff30a3500 f32e4a791cc5a8ca 01ff109a53a1d926 ace6e0af7ac1ba0f 6977720a0c9331b4
        a51d39af8b43a98d d22d8c01900f084d
    """.split(),
    "campaigns/hardening-only.toml": """
        c73bdc868ee56503 3e1dfcb63c04565e 6d0417c47702eb85 b0717159acf9d81c 2c0f061bf93d8dc1
        17bd47129c319404 56bd4e5d7ec961fe 2465292fa702b660 64c8f9db2a180c44
    """.split(),
    "campaigns/ni-y2o3-ods.toml": """
        c1a1f7d07406322f f93a70b8126d2fee 41b3a7c27f26e729 cd6a019c9e792827 1a4ed8edf059f945
        33abdc085c8e0856
    """.split(),
    "campaigns/planetary-balls.toml": """
        676895af0faebba3 bc8d6b034f4729b5 214f98e604302e96 db3b748fd67d15d5 613f12d6233d6e30
        ed97e925efb4fafc 5bea1109a08a2380 a9eb1c9ca659619b 2359bb66ae64cc54
    """.split(),
    "campaigns/smoke.toml": """
        eff9fbab0e4905b5 f806db7393672f9d d2bb03e131f5e803 5ded69db511249dc
    """.split(),
}


def test_the_ids_are_those_of_this_model_version():
    assert MODEL_VERSION == PINNED_VERSION, (
        "MODEL_VERSION changed: recompute the pinned ids (see the module docstring)"
    )


def test_every_shipped_campaign_is_pinned():
    shipped = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "campaigns").glob("*.toml"))
    assert shipped == sorted(IDS)


@pytest.mark.parametrize("path", sorted(IDS))
def test_the_scene_ids_of_a_shipped_campaign_are_unchanged(path):
    assert [scene.id for scene in load_campaign(ROOT / path).scenes] == IDS[path]
