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

#: Computed at MODEL_VERSION below (0.6.1: issue 13's physics on the compiled kernel, the
#: agent's film counting multiplicities).
PINNED_VERSION = "0.6.1"
#: In the order `masweep expand` lists the scenes; whitespace-separated.
IDS = {
    "campaigns/al-pca.toml": """
        043c6c7f5bb4847a 97905ac7aa788dce c173900dc8edb0d2 b2e207792dfd97e9
    """.split(),
    "campaigns/cu-nb-attritor.toml": """
        712dcd6608162e66 ec39e760d33c0558 b6d87a9f49e39a09
    """.split(),
    "campaigns/cu-spex.toml": """
        7c5009e653f4efd1 d554710d8547f443 181ed09aac443837 1b3f138d1ea21044 57158c034361ab76
        99267de49c2b8830 bbf4d6e529501ee0 9a15e33002499369 104a7904d55de0dc ce08bdc32335b700
        509f6c2a2bcdbbea a191c3779374abdf f423628b6d564d52 660b8f3ee4e2e698 187d97abf6ed579a
        f8cac2d25f59450a 6b380730d33cdbfe acb207701552c574 8eacfa8300e0553c 78894758279b1032
        8af2e14918611387 4f6f82d27d2bed66 ac7461738f8c9b95 2580e6c06f02827e 29bf08b02820eed1
        a7c540b18865bfe0 472e6fe5988ac564 d2a576947e99adb1 5d7326f0649635af fb081776076e746d
        bb08a0b08307e2c1 8711d698cd1544c1 5bd9838c9bb81062 7bbdc922ba0a2bfd 616eacd16eab9b03
        06597bf35e859f42 59c821de71da7f2f 99c1594bd2d28530 c7b6fbc2029a8a0d f2fba6a9a44cd14d
        edc53bc319118507 a4ee2007a3c88b69 4d1a53d13a32e8f8 46ef76b6df89d6d8 3a782cac34d99372
        612c59b2638db064 a61490d3b91ad3bd 0e6703996810bd34 62314f9a05e24f7c 2d78423b121e7dc5
        3823898ceb1faac1 5040fb8391e9d16f 0b816efa16a6cd98 3ebb751defcc890d 2cee05fa14c90425
        b9957fc90d1b0229 a2d7f0c5aa92a3b7 a6538d9535605ee1 5b5dcb3f51e4dbaf 2f67bce50c49bfd4
        d913e674e23b52c1 2ae40b67e0141e40 4b79978335ee1883 79cc4b58dc262b0d f42759a216eff287
        fa14c665a5b549ec d4d49bb22fe990d8 5f6324775aa53cd7 ca16298ccbe0b62e b2109fee8f651fdb
        7e63eacd5891f03a 2144cd62870547cc
    """.split(),
    "campaigns/hardening-only.toml": """
        6963f4c41bf5cb2e 06d70812bc342d27 a5db3b8c9b42bdb5 1457ea55fb71bfa7 a3a8e6fc65fbee49
        744358cc69a0ee93 ae9b65ae174e2a39 d16c0a5320083dea 8af0b6e0cbef913f
    """.split(),
    "campaigns/ni-y2o3-ods.toml": """
        2a4e656d97f904a9 f06be1753e96c045 70ae0511eae8eeb4 736e88c3d10851f3 28968d48a3ae68fd
        d31f7915aa0eb977
    """.split(),
    "campaigns/planetary-balls.toml": """
        a73c4cb032b4c12e 3b83b2ce2e9a80ea 66bd359a3a6b6ef5 0c056c9cd40d51d0 4296f007278a337b
        8489a0022bf47576 79ae6b3efe0f4537 01d03682e0b52cf0 6f85bece960dc0bb
    """.split(),
    "campaigns/smoke.toml": """
        901500189b96aeda f21d750ed1f354a9 a29647480b63f5bc 056fe8facb1dda8e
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
