"""Effect `dispersoids`: the dispersoid terms of Eqs. 5 and 7."""

from model.effects.base import Counter, Process


class Dispersoids(Process):
    """Share of each caught particle's volume that is dispersoid species.

    By Delesse's principle a section through a particle shows that share as area, so it
    is the n_d r_d^2 / r_p^2 of its face; the weld criterion combines both faces.
    """

    writes = ("dispersoid_fraction",)
    counters = {
        "validity_weld_blocked_by_dispersoids": Counter(
            "weld attempts whose dispersoid term exceeded the matching area (Eq. 5 <= 0; no weld)",
            "information"),
    }

    def impact(self, ctx):
        ctx.values["dispersoid_fraction"] = ctx.mix("dispersoid")
