"""Random streams derived from the scene's seed with numpy's SeedSequence.

Each purpose has its own stream, keyed by a fixed number, so that switching an effect on
or off never shifts the numbers another part of the engine draws, and results never
depend on call order or process.  With common random numbers (the default) the streams
depend only on (seed, replicate): every point of a sweep sees the same numbers, so
differences between neighbouring points are not swamped by noise.  Without them the
physical scene's hash is mixed in, giving every scene independent streams.
"""

import numpy as np

STREAMS = {"pairing": 1, "impacts": 2, "angles": 3, "speeds": 4, "fragments": 5}


def entropy(scene) -> list[int]:
    words = [int(scene.seed), int(scene.replicate)]
    if not scene.common_random_numbers:
        words.append(int(scene.physics_digest(), 16))
    return words


def make_streams(scene) -> dict[str, np.random.Generator]:
    words = entropy(scene)
    return {
        name: np.random.Generator(np.random.PCG64(np.random.SeedSequence(words, spawn_key=(key,))))
        for name, key in STREAMS.items()
    }
