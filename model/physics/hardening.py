"""Work hardening (Section IV, Eqs. 2-3) and the registry of named hardness laws.

A hardness law maps accumulated plastic strain to Vickers hardness (Pa).  Every law is
capped at the hardness of the grinding media, which the paper assumes the powder never
reaches; reaching it is reported through `Clamped.clamped`.

Adding a law: one function `f(strain, **parameters)` here, whose parameters are material
fields (model.config.parameters), and one `HardnessLaw` entry in `HARDNESS_LAWS`; then its
entry in the compiled kernel's table (model/engine/compiled/gate.py, HARDNESS_LAWS): False
runs scenes that use it on numpy, True once kernel.c's `hardness_law` implements it too.
docs/adding.md lists every step.
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from model.physics.bounds import Clamped

#: Largest eps / eps_c the voce law evaluates (beyond it the law is at saturation).
VOCE_DECAY_LIMIT = 600.0


def flow_stress(initial_flow_stress, strength_coefficient, strain, hardening_exponent):
    """Eq. 2: sigma_y = sigma_y0 + K eps^n."""
    return initial_flow_stress + strength_coefficient * np.power(strain, hardening_exponent)


def ludwik_hardness(strain, hardness, strength_coefficient, hardening_exponent):
    """Eq. 3: H_v = H_v0 + 3 K eps^n (Eq. 2 with H_v = 3 sigma_y).  Unbounded in eps."""
    return hardness + 3.0 * strength_coefficient * np.power(strain, hardening_exponent)


def voce_hardness(strain, hardness, saturation_hardness, voce_strain):
    """Voce saturation law: H = H_s - (H_s - H_0) exp(-eps / eps_c).

    H_0 initial hardness, H_s saturation hardness, eps_c characteristic strain.
    """
    # Past eps/eps_c = 600 the decay (< 1e-260) no longer changes H; the cap only keeps exp
    # from underflowing at the accumulated strains of long milling runs.
    decay = np.exp(-np.minimum(np.asarray(strain, dtype=float) / voce_strain, VOCE_DECAY_LIMIT))
    return saturation_hardness - (saturation_hardness - hardness) * decay


def refined_crystallite_size(strain, crystallite_size, steady_crystallite_size, refinement_strain):
    """Crystallite size after accumulated strain: 1/d = 1/d_ss - (1/d_ss - 1/d0) e^(-eps/eps_d).

    The boundary density 1/d saturates as the Kocks-Mecking dislocation density does (its
    square root follows dsqrt(rho)/d eps = (sqrt(rho_s) - sqrt(rho))/eps_d), with the cell
    size d = K / sqrt(rho) of Holt (docs/model.md 6.3).  d0 is the powder's initial size,
    d_ss the steady size milling reaches.
    """
    decay = np.exp(
        -np.minimum(np.asarray(strain, dtype=float) / refinement_strain, VOCE_DECAY_LIMIT)
    )
    inverse = (
        1.0 / steady_crystallite_size
        - (1.0 / steady_crystallite_size - 1.0 / crystallite_size) * decay
    )
    return 1.0 / inverse


def hall_petch_hardness(
    strain,
    hardness,
    cold_worked_hardness,
    cold_work_strain,
    hall_petch_coefficient,
    crystallite_size,
    steady_crystallite_size,
    refinement_strain,
):
    """Dislocation hardening that saturates, plus Hall-Petch on the refining crystallites:

        H = H_cw - (H_cw - H0) e^(-eps/eps_rho) + k_H (d^(-1/2) - d0^(-1/2))

    with d from `refined_crystallite_size`.  The plateau is predicted, not given: at d = d_ss,
    H_ss = H_cw + k_H (d_ss^(-1/2) - d0^(-1/2)) (docs/model.md 6.4).
    """
    strain = np.asarray(strain, dtype=float)
    stored = np.exp(-np.minimum(strain / cold_work_strain, VOCE_DECAY_LIMIT))
    size = refined_crystallite_size(
        strain, crystallite_size, steady_crystallite_size, refinement_strain
    )
    return (
        cold_worked_hardness
        - (cold_worked_hardness - hardness) * stored
        + hall_petch_coefficient * (1.0 / np.sqrt(size) - 1.0 / np.sqrt(crystallite_size))
    )


def constant_hardness(strain, hardness):
    """No work hardening (ceramics, or to switch hardening off for one species)."""
    shape = np.broadcast_shapes(np.shape(strain), np.shape(hardness))
    return np.broadcast_to(np.asarray(hardness, dtype=float), shape).copy()


@dataclass(frozen=True)
class HardnessLaw:
    function: Callable[..., np.ndarray]
    parameters: tuple[str, ...]
    description: str


HARDNESS_LAWS: dict[str, HardnessLaw] = {
    "ludwik": HardnessLaw(
        ludwik_hardness,
        ("hardness", "strength_coefficient", "hardening_exponent"),
        "Eq. 3, H = H0 + 3 K eps^n (unbounded)",
    ),
    "voce": HardnessLaw(
        voce_hardness,
        ("hardness", "saturation_hardness", "voce_strain"),
        "H = Hs - (Hs - H0) exp(-eps/eps_c) (saturating)",
    ),
    "hall_petch": HardnessLaw(
        hall_petch_hardness,
        (
            "hardness",
            "cold_worked_hardness",
            "cold_work_strain",
            "hall_petch_coefficient",
            "crystallite_size",
            "steady_crystallite_size",
            "refinement_strain",
        ),
        "H = H_cw - (H_cw - H0) exp(-eps/eps_rho) + k_H (d^-1/2 - d0^-1/2), d refining with eps",
    ),
    "constant": HardnessLaw(constant_hardness, ("hardness",), "H = H0 (no work hardening)"),
}


def capped_hardness(law: str, strain, media_hardness, **parameters) -> Clamped:
    """Hardness from the named law at `strain`, capped at the media hardness.

    `parameters` may hold more material fields than the law needs; it takes its own.
    """
    spec = HARDNESS_LAWS[law]
    raw = spec.function(strain, **{name: parameters[name] for name in spec.parameters})
    reached = raw >= media_hardness
    return Clamped(np.minimum(raw, media_hardness), reached)
