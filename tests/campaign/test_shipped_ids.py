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

#: Computed at MODEL_VERSION below (0.5.0: per-species weights and species_d50, issue 15).
PINNED_VERSION = "0.5.0"
#: In the order `masweep expand` lists the scenes; whitespace-separated.
IDS = {
    "campaigns/cu-nb-attritor.toml": """
        5bed199bee4f25de 89d0b33fc358cb7a d4c09317af21331b
    """.split(),
    "campaigns/cu-spex.toml": """
        d7ab45b1bfa79d9a 8462ee27bb17c852 3c88aa14970a29c9 941581bdd44d913a 2f81342d3b34e21a
        6b776b764d31c8cd e67a3f8e975a1016 381bc036adefc73e e50425f696641bcc 42d842b5653599e7
        b855565bf484adfc 61ec8783e2663f9e 6b3d2928fa50f194 096541a101b73928 b8f220ff5f2a167c
        74507493eda8561b 47f932a316e65979 3f0c8b0154de2f29 e34cae5e50365ff8 de15687da43cf99c
        ef9280543c7cc565 f534ad3402c9c552 1f9f4544de638b82 c33ee0392d030b9a 60d5f1ec07b0ad09
        0e950c4971cbc0e3 f0d4d9892266f022 78a160ae82778872 8057a7bbeacc0723 627930afbc5fe3b0
        32869d6ec5dd7f9f d2712d3690707c8a 0297d42adf8dfc5f 0df559bcb6a13f14 17b9a8bcd24d9d8b
        3d98461d99a10614 33b97cc950e8f59b d607a96d4181b082 e2076761b69ccd96 c6f2575549ccda5a
        d0ab0d6007903462 0f3f904e5dacf927 91f05d71cbcf88b6 567e8263c0b4a714 2989cbb3a2ba8902
        12372d39e1e6cd15 355b2b4269481cfd 99dbe0ad423e4ddb
    """.split(),
    "campaigns/hardening-only.toml": """
        f71e01e9f2d57cc0 6afee89caefcd6a9 8a7679350fd327e4 d7441241e9513f7e 1475b49675843b83
        6fe225032a40ae45 ebd73bd073f762fd 401648d61023a9c3 702e31845304f272
    """.split(),
    "campaigns/ni-y2o3-ods.toml": """
        699dfde487831c61 21b68c26d32d9362 d732b74adcd3ac8e f75b23c1e2ba1996 7e7209266942b213
        9dd36bf3a026c0e6
    """.split(),
    "campaigns/planetary-balls.toml": """
        40febfa0a3c73406 3cc17f1bcc06d858 1285ad0f2f69e0f7 15e7c9f47b957c0e aefc1a104caa1a01
        dc05690690665d49 a97c1d7a52001ba6 23ab1543c2bc6fae 8db81801165436cb
    """.split(),
    "campaigns/smoke.toml": """
        4673bbf6bc5ffd39 67d6ca42dd94a0a0 257a438d18e78a74 f00c8c6a3ff32664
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
