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

#: Computed at MODEL_VERSION below (0.4.0: multi-species and every effect on the compiled kernel, issue 15).
PINNED_VERSION = "0.4.0"
#: In the order `masweep expand` lists the scenes; whitespace-separated.
IDS = {
    "campaigns/cu-nb-attritor.toml": """
        daadf4016db0b5ed 1fe22f593ec7037f f37b487da2ae7bba
    """.split(),
    "campaigns/cu-spex.toml": """
        5764a6d9590f1f14 0864eac69c646b6c 2fd419614557dabe 4b140dd0df9c4200 0d808e9c91b6946b
        3b67c1fa74d9c25f 276823b210d1b998 8f7ba0e92b198310 cdfe171b570ebb78 33038214c4ac77d1
        ca00c965a71d916f 7894668eff0f862b 1a21d81bebc9d097 4027489396af0410 e631ff0664e42b97
        79b3fd1ae7c36eeb 1b5676045cc5c00e c07bc64ecba1a4d3 4e6974bba71dc4cd 76e2328fe7cef26c
        a2e32fa260f88c25 7b991f3c3f7a3f8b 963d0700e9b424b3 1f3c4cc2df4a6268 b03e3e82ff24c042
        e0c4eff1c61dd01d 73a2e583ee220ccb 129161e3052a0551 843f68873d9d3b0f e07316f80f706f11
        d62cc7a446fe1af6 b0c886016c29ab9b 2f9366b2442664f2 2248296991984f19 fcda217ae90ab4f9
        d32167d55c5baaec 35623b1d240fdbb6 d4120bdbc65ac09f 4c9ca18b11cbe441 4e13571ec4710f1a
        47a7625f3f6392ba b2517afc3c913452 b366f07abf5fcfb3 3192f9ddef1ba76f 9fd46861fd56d8e3
        db6a43edcadc5006 586abebb73f38864 569c87a6b8e1f919
    """.split(),
    "campaigns/hardening-only.toml": """
        cd39b507ab2ac87a f3cfde8d494c94f9 41ee6dd0635ee2b8 29c8415bd9196dd9 a82eb8e2a3687ebf
        1f0852a43de229af 604b6ce357fc6396 74197cce3bcfda15 268e4917a9a25b0e
    """.split(),
    "campaigns/ni-y2o3-ods.toml": """
        69e41651c39a8815 8247ecee8e5601b6 d9e9f3783b2b7c16 9ad599ed11d984e1 df21192bcbb8ae5b
        66639607c526b4cb
    """.split(),
    "campaigns/planetary-balls.toml": """
        f5efdbf1677c043e 1b31ca47f2701f37 f2be664ff87e6f8e 95d3470721d3c70d b6bfebf375730f1a
        ec9a32cb9271f669 ed7fb96da08a9149 450a44c5df2ffda7 6565998f7951c779
    """.split(),
    "campaigns/smoke.toml": """
        f2a44d6e0e6a6bf8 b2273f0f264328b6 4045b90fb0b73a78 cf5fb0bcdee1ab3d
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
