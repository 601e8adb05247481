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
        a558114ce0b40e22 ae9f56cf4a2d4d5e 926cc07c63cbbefe
    """.split(),
    "campaigns/cu-spex.toml": """
        141910932d044547 21de8bc4b36328bc 2b4cc258d24dc634 2507418936d6f5f2 814f0449cc9a8550
        ee1b33ea1ce2125a 04264982c5d1fe26 7d1b249b2e79e859 be176512173959be a20f1e46b6c98b3e
        8521e2568cefc023 7b6e558feee0df7b ea9b4749326465a2 3dc28bf5bc5a5591 ed0fc95bab9fa2a7
        ba7fadf1f2691ceb 33c7b7380975a0f5 78c77dcab9d44c86 7073b6a6b1d29b3e 05318592139a602f
        f953b0d6f0a64876 67cbb13bd819313e 85e1225fabcde9bc 32f7193a6f776add fd13a7b9cfe8be1e
        1478721e7f553b55 d572964eb4607c30 99b92ad2433398b7 12f05b9e016c25a4 2b1cb2c7559c3305
        e0ebb64a05875f52 d8a9f004aefb878c 7b938719c8238f04 dd308345c037e004 86d3a17c9caf23e8
        175d44f8aa000e9c 2e3058de64551f34 bae8fb1097a84c5b 3b77168e739111f2 01c563f59f8511ee
        02be362c989ec888 d8636eba28e231ef c9ac48e629fe4f49 95234bcd302c27cb 1a5a196f89b2d6ee
        d1638bb416066edf dcfb98b7b40e62b9 7f5a603f58766c9f
    """.split(),
    "campaigns/hardening-only.toml": """
        bbfa9c098c3b8bd3 c8a21533f0179357 d7d822e455b8fa90 ab33bd871cd329b8 e225cc6ffa5cc6e6
        5b86a05e09ca58e8 77aa0749e73e6368 8c36a2726e88b375 d52805de48b76627
    """.split(),
    "campaigns/ni-y2o3-ods.toml": """
        226ee8dab435214b be1a660fdb8df462 9b17db6c0fea5c6a e21ad2776e73a143 dac71ebcb3af8af7
        673d953c36a22750
    """.split(),
    "campaigns/planetary-balls.toml": """
        decec6010427aa44 9571c0a38ed43789 2c071f7bfc9c6aab 8a3e2c63977a9ffc e6e95da970d313dd
        6f19dc63a20f1262 90ce99feb19b670b 1be9ecc27ebe1164 b86c75a1e84a1c18
    """.split(),
    "campaigns/smoke.toml": """
        5e9589fa8789d47e bcc800e9a9a6e10a adb1e1a25f1c282a 818e8c074e846e30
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
