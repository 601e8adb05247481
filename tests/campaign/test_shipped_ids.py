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

#: Computed at MODEL_VERSION below (0.4.0: milled powder, issue 13).
PINNED_VERSION = "0.4.0"
#: In the order `masweep expand` lists the scenes; whitespace-separated.
IDS = {
    "campaigns/al-pca.toml": """
        c1fd32ce2273dfe6 116179263100ec71 529df3a2ec65e568 bbb46b3c95904718
    """.split(),
    "campaigns/cu-nb-attritor.toml": """
        30150cb504b9d4bf f1569394de51b24e 21e432f6691cfa46
    """.split(),
    "campaigns/cu-spex.toml": """
        a4b1b775187271e8 c8ac6d6c02af442b e0f388d8b6d98f4a e1a7e0b41832eef4 6403caf64443062f
        3dfce5acf0a80f05 371e357328cc120a 0524cc073a5b35df 54dd9c796c2b5f7b bc6825ce55f20f8f
        8a595d7b7ca680bc 4934bf102124ff8c 6404f7c565db0a68 763df313eea69a80 3a2568dbe1a9bdaa
        eca4d0fccdabe106 ac3d95a941319284 b79c3e2022e53f86 d247afaae7724487 88a012f896295e20
        0a532dd5738df1bd cca90c156709f4a1 966fb0e809d36ae8 1e99dbc8f6d49327 25470da02b3dbedf
        84d9907f697b6be4 ccb7a76b991d36aa 5ed2990d979c8c5d 5aa37c513972b684 70396ea7bf90f4cc
        c93ff4c6ecb0a62c 25e63ff180aee3ca 5bb30dce602bdbc3 453372006798d121 dfe15b8acbd5bfab
        e3be5fe2c876f2c2 8d4eef9d8bb35abc 8ebb23b39972e677 fbd1929952c9af8e a5b62bdad0265882
        caa97cf5b3e5b59e b48739c73013ce6b ece10bca39e673b0 cc0d42d15adde1f6 5c9e8f1380f48e84
        c4666847adfd4735 c76a7ee68a40170c 387d51fd03441d7c caaed7f71d6c298d 2bab9047b5ad4ac1
        7b960bbbf4731f1a 37dbe6278cf80936 f0da394beb7e46b9 27733c7dc2f8721c cc14f901fc3593d5
        0b77cab8555d5a6a f0fd00a3ce4f7629 4bfb1d6e21235a85 47d862143d136f36 4f49c06dd755e6c5
        f75f871ce291fb5c 507492d5240931d5 51c8f746d560c2e0 285a66bfccf35e6d c56e2dc1c5cea08e
        50303541d48d787c 9786fe87eef596b2 d13582ca33c8de1a c2afafe63632ab39 f4e94425cd03ad1a
        688d62f7c29d7805 c397ddfe5561839b
    """.split(),
    "campaigns/hardening-only.toml": """
        18514369a5d0f4d9 2cf64b11c0df7c8f 36b6b335c10e3115 fd70cbf9d3dd89a3 e116eccc2866cb7a
        833295e6bd3d6259 56fb58f2f49bf6d8 e8fac1db00ab575e 32f37f0a9f8f9941
    """.split(),
    "campaigns/ni-y2o3-ods.toml": """
        339c3a44f068442d 8df725d59cc9802d 0a23edd1d9e3fc74 481afd9cc695d1f2 da7fe400166c9ad1
        21ee742ad0d56720
    """.split(),
    "campaigns/planetary-balls.toml": """
        91dd7a43af7dfc34 5b7e19d15698266c 14759e94e7584454 149c810d5c0abfde 86ff678ba2516772
        5bc2b13a22dd659a 382a13f2596bee07 a277926bcc3aed02 88f584e32c589e72
    """.split(),
    "campaigns/smoke.toml": """
        b6323436aee4b288 f160bfbda0bd61ee 7cd170b3a05123ea 951aac124f7c0cf0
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
