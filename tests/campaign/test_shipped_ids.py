"""The scene ids of every shipped campaign, pinned.

A scene's id is the hash of its resolved parameters and model.MODEL_VERSION
(Scene.digest), and a resumed campaign reuses every scene whose id is unchanged.  Moving
or reshaping code must not change an id.  A change of MODEL_VERSION (made whenever
results change) changes every id: then update the ids below deliberately, in the same
commit, from `masweep expand CAMPAIGN --json`.
"""

import re
from pathlib import Path

import pytest

from model import MODEL_VERSION
from sweep.campaign import load_campaign

ROOT = Path(__file__).resolve().parents[2]

#: Computed at MODEL_VERSION below (0.6.8: oblique impacts trap by their zones; a counter of
#: flakes thinner than a few crystallites).
PINNED_VERSION = "0.6.8"
#: In the order `masweep expand` lists the scenes; whitespace-separated.
IDS = {
    "campaigns/al-pca.toml": """
        eb6a5c89e7ff9e36 361a6c6b277e0cd2 840dd3eb711f69f1 01411fa995bed9fc
    """.split(),
    "campaigns/cu-nb-attritor.toml": """
        bc2b740e40fc0195 0848f50d9cbd34d1 75557c60493aef70
    """.split(),
    "campaigns/cu-spex.toml": """
        9e0b929ec718fd2d 6c53b9888a55a2c3 b88760941cdf4e42 f7e5a3e68ad69b0b 0328bf3a70f2ee39
        d2e056f8d5c38891 a9a45b6f8978ca0d 8a1425087e74ab6e 25aba2fe2a8019f9 8215b6713f6de30e
        18ea4c9d275006aa ae86fb624d1b146a 2ab146f565d57722 653a637ca9bbb6fa 358f629fff619a7c
        916a7f4e1938e2f8 2bd49480f2f9e53d 988f0b4f8e705633 c676185914e1a6a2 4915cf8fb5235a2b
        b7244b4cbde0f041 f4c7b795c2ee0663 e99a17936cfc89fa 55777363b62bad90 c8cdd0d75af27fdf
        a7cd27952caea8fb f7e46078664359b9 cd0f219e175cb513 51c3896fecfbd5ac f094aef088f321c8
        3b455b4782933133 4fbf509d1a713b32 ed2cc015b79872bf 02dc08277dfea2b0 3c436c30f2b8dba3
        140d7126eba201d3 5e763b7a897476e1 c9fcb3349aaf77c2 5f12e29be5e6d2a8 abed5134cd658dce
        b41b76a4739489b6 abf64f8215b59b7b 94834b68392af304 ec5dfc2706a8cf1a 3574f785000c3a6c
        f140de888cf08e43 7513b963539bf127 3f4fe08472efff39 57a24f53a8618d68 eb377cf8619be31b
        f308b1ab7ad65a40 7340c62d34c46e7a d090a041e0af8c04 d98499d60dd056a6 0375463fb6902e94
        20d3aa0dee937668 7214fb972ada4b1c 30cb79baf955332c 47dcb928864712d4 338757db5c36ee91
        b8eab4128d110e84 78e4d27830dcd837 91d0488a3e24ecd3 f1c19851570ccb81 a734ed8d9646a402
        eb380e9f2f0c99b6 47067f8478b9b1a9 ddc31925ccfec349 60addf8f8a5f5ba6 ef2469afc348fe24
        1f6a114f1d16e532 5b86b54ee67c49ca
    """.split(),
    "campaigns/hardening-only.toml": """
        a00f4ebffd533137 c242bd25f8edf23d 8228496aaf3965c3 224956c4955ed907 df9cd34f6037e4ff
        898b75af2c3eb257 93188d94fa00a55c 87ba88eb487a53fd 973b0a27db6241ab
    """.split(),
    "campaigns/ni-y2o3-ods.toml": """
        f48bddd009f4e8fb 55fa66369780b025 de4c3c9f75da94e7 f8997d66d4bffa24 e88841e996dc0b2c
        48d849a684584abe
    """.split(),
    "campaigns/ni-y2o3-fine.toml": """
        157a4fa51a17d59f 7edb864f3ad86761 604e14db290305a3 cb3765e0d87f6b69
    """.split(),
    "campaigns/planetary-balls.toml": """
        391933af7cfbfeaf bd7884399f2e244c 87dcd56aafcdf2ab d2cd3467c6ac4717 4a4a7e4db7b30db5
        53aca8ab152907c8 07864098ce92fad7 833bb73baf075d06 297a20d657036f70
    """.split(),
    "campaigns/smoke.toml": """
        c6a2c2f59e6b015d 4bb4e1da68f99589 c4bdd8bf6a1afb5c a3fb8609eebf3a9c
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


def test_the_makefile_studies_scenes_that_exist():
    """`make accuracy` names a scene by its id, which changes with MODEL_VERSION."""
    makefile = (ROOT / "Makefile").read_text(encoding="utf-8")
    studied = re.findall(r"masweep accuracy (\S+) --scene (\w+)", makefile)
    assert studied  # the Ni-Y2O3 scene of the species shares
    for path, scene_id in studied:
        assert scene_id in IDS[path], (path, scene_id)
