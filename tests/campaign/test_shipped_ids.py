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

#: Computed at MODEL_VERSION below (0.6.0: milled powder (issue 13) with per-species weights (issue 15)).
PINNED_VERSION = "0.6.0"
#: In the order `masweep expand` lists the scenes; whitespace-separated.
IDS = {
    "campaigns/al-pca.toml": """
        406912b0fea6df9f d8d6b80a38561a7d 763ce7a3845a3240 a4586eaf02aa8b14
    """.split(),
    "campaigns/cu-nb-attritor.toml": """
        66b0696cc336fe4f 13d119199b8aae78 8a97bac0a81b2f9a
    """.split(),
    "campaigns/cu-spex.toml": """
        d7077715b4f570dc d9ecb0c28fe0c872 47bfd9ed0677e2ca 1d008c170d192a4b c88eb2b2462b8fa8
        fe6ffd55f2ad20f4 1bea95c9f6a9a5d6 a26ec26284eec3e2 3ca7a0b036b35b38 7b48eabc6ab3ef71
        d0d5836e1cbd8887 1ed6b48a00bf939a b67844054b90dad9 649489be1ed5303d 3c5b34414d112b67
        190b666f4ace902e ccbe1693bd2df8db a162142082979327 f14f875a33c6913d d68b19a106323996
        dce75c46f5832dff db824d910f576a6d b3abdfe78678b936 3978178b0dd04390 1d05d310252fb883
        02da6cf20f1887d5 ff964a9749ef42a3 f19419b896eaa80b 6534a680aa95b4b1 57cc2bbbd38ba4eb
        e04e0808578b51da f6c5fe8137975cda b4ac7e1b78a65c6a b81533c886dc050f c8d3f6d2643b1a35
        192808c17b115d48 837aef61a4b2eb0d 8fb576847a911191 1e78be29af9bf768 486d1fa383fae9c2
        88faf73506ccce9e 6583d35363024fb6 255369fcd7e00c25 93b99067034d5440 1985b0d0847bb2ac
        bb74522c634f4b00 3aeeb4d9ed085f7d 8c188c171da3390f 8a1e1c46a8eda67f 4490c21f93e14d9d
        4ed4c2331de02fd1 d20f51f0e03e853a a0e636aa4e3561fd 823b4a48da77540e 127958285b1ea8bf
        1db33d4ef865c1df e2a8cc51a670e7ad 4b56ca85b984325c c700cd4ab55a520d b46247cf9d3895a0
        45bf81c48202052a 772c96c07a55bcd1 f42d9cb0338b14e8 6995ea8de24ea5ae 6311005035efab65
        8d99b2fe27d5bde9 cf63a39a66d21a07 3af0a05620d4b6d7 2b81df72453e9a05 811989bbfc1089df
        72c6e9fea199e174 fbba66cc5fba9e72
    """.split(),
    "campaigns/hardening-only.toml": """
        f9562498c143ea85 3587b4b22a6f223b eeea0519bceb08ac 3f445734990b04e0 1fda84d45a31a215
        4f316ae4e8c1aa63 22114420db5207d4 3be44bb412bd4814 ee3311e179de5e2d
    """.split(),
    "campaigns/ni-y2o3-ods.toml": """
        d311220303b4aa25 8cb16aa4e7e35a7f b838ccda04a67835 c7767d9827f747d0 d7f869edd1c252ba
        5b70f51384c096d4
    """.split(),
    "campaigns/planetary-balls.toml": """
        bd9e25a7b865a4da a83c955972feb11a 34354e448680871e 1906c997390e6a51 701034f1eb8c4019
        b6777597a10ebd6e c53f241c2c4d3211 f6cb73ce43eae5c2 c190b1fa637e3840
    """.split(),
    "campaigns/smoke.toml": """
        1283f1babde5ca58 ca05bce9e1e40229 6236776a89889788 ee3fadc9afaaa9a7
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
