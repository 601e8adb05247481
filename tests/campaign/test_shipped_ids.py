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

#: Computed at MODEL_VERSION below (0.6.5: merges of particles with weights of their own
#: pair them within an impurity class; results by number unchanged).
PINNED_VERSION = "0.6.5"
#: In the order `masweep expand` lists the scenes; whitespace-separated.
IDS = {
    "campaigns/al-pca.toml": """
        d9bb46d42e58335e 729e8d9b3770f5b1 6ebe92eacdd914f9 9b81b4ca16eaa5eb
    """.split(),
    "campaigns/cu-nb-attritor.toml": """
        3ae08531f199aae1 a21e4460c6e80929 47ffc0fe0f253569
    """.split(),
    "campaigns/cu-spex.toml": """
        86e2f14811789fdb 90b2715b863e8b10 ced9d27b334f913a 7c99206536af0071 8e5623a477d36a59
        152dc0ad81ffb161 5f7935a707f77049 01671f09d26eef72 238ef248e4d230a0 46468c45eaaebde6
        70c58fcc96474900 3eee976ed854d3b6 b9a6ec60777cd059 d65b687bcf7f9504 35c316e8338dcfc9
        4af705b4fbbb34fd 80f3dd4baf139c0a 7989d990d9245662 93cf28f5eab65ced c2a5fa07af6b4ad0
        460f7ac9f81ad19d 5615a11e4676fbfc 0c30a2f3e551b25c 7c16f8c8ed48c628 71cbc2ea93258e35
        5e7873c4b531b82b e7cdf43a1ee5bb58 690ec88fbe6ff8b2 741464bb961ffde4 2487b6fa26a3558f
        dd446d4183bb510c 9ec44082e5f24054 34681dda388efbc7 54466631b52348a3 10272ad615f110c3
        6e46be63bcf40471 1e56e0b2c4e5c623 5da2ab1c16acb70f eb611c6631c3b154 029161edd93e0ee0
        a2879ae4a3ee3937 c273a32a8f8a947e d9228371f8c549da e1f5275729c692c6 df80e2a339ce3548
        0f8a2da3d7e8c137 6330f62000ba9e5e f9477a0c07fd3c49 00b4cd22d3a596d8 924c1f4d83d60490
        d2685f558f469256 adb7f34297a62360 a6a4f57a7583c579 3bf50445ddfe38e5 bbb346e17089bef9
        f113934a706e8877 60a5f4f4a4d5abb8 2eae2e01039f9af8 f2f89de2c3bd65c4 2fd6ad49a7a71c34
        3b781b973fe4f195 73644ddb9810bd1e b74be74437db3d98 56737f68de6a5479 c75a813fb3f3a34b
        eecacf24a3f9435f 72b616f7edfcfe8f a556986d8d14de8a 5c5a308fe59f92fc a3d1df1632573b40
        f118a8038b2216af 3b1332e35921b112
    """.split(),
    "campaigns/hardening-only.toml": """
        3d9558e9fb844f30 1eaee051eeb20f35 a9984697326bf9de 04d31d8865537bfd ab69b727257be2b1
        77291fc578511c79 d4497ce429582bc5 2644bd1f6bd1509f a2c5d5d670449e0a
    """.split(),
    "campaigns/ni-y2o3-ods.toml": """
        53e18dd4e616ad6a ac5ee228090eeac6 4d23d79670167284 8b6d91b6d7dbf531 dd0381b41e101076
        803faac0a0466fa2
    """.split(),
    "campaigns/planetary-balls.toml": """
        6617f3a668f722d0 015559e4b3a5c7e9 98ec8865220f7058 eaa2d4693222ea8c 70f21aa55fccd745
        692201d72d4b134a 535e8f7570d082fa d0f4633741553d84 5e70fa91b9620e59
    """.split(),
    "campaigns/smoke.toml": """
        dbd0f2b1db470458 c26062e6916407a1 33ba2e3660629fd1 c84b42a9c0b97e91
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
