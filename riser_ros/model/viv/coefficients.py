"""Coefficients of the synchronisation model (docs/physics.md, "VIV: the synchronisation model"):
the published sets ``viv.coefficients`` names, the amplitude-dependent excitation C_v(A/D) and
Chaplin's drag amplification.

A set fixes the cross-flow excitation C_v [-] (a constant or a table against the cross-flow
amplitude A/D), the band of non-dimensional shedding frequencies f_0 +- df [-] the shedding
phase can lock onto, the in-line excitation C_vx [-] with its phase-coupling alpha [-], the
higher-harmonic coefficient C_hh [-] (a cross-flow force at the phase phi + phi_x, about three
times the cross-flow frequency) and the drag coefficient C_D [-] it was fitted with (None:
any). Sources, each quoted in the set's ``source``:

- ``generic``: the generic set of the open riser codes (C_v 0.8, f_0 0.18 +- 0.08 as MoorDyn
  v2 ships them; in-line C_vx 0.85, alpha 0.15); fitted to none of the tests used here.
- ``ulveseter2019``: Ulveseter, Thorsen, Saevik & Larsen (2019), fitted to the NDP
  uniform-flow tests (C_v 0.85, f_0 0.144 +- 0.064, C_vx 0.75, alpha 0.15, C_hh 1.5).
- ``andersen2024``: Andersen et al. (2024b), fitted to the NDP sheared-flow tests, cross-flow
  only (C_D 1.16, C_v 1.28, f_0 0.131 +- 0.066).
- ``thorsen2016``: Thorsen, Saevik & Larsen (2016, J. Fluids Struct. 61), C_v(A/D) of their
  Fig. 7 (as digitised by the CableDyn project) over the band 0.10-0.26, cross-flow only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Thorsen et al. (2016) Fig. 7: C_v [-] against the cross-flow amplitude y_0 / D [-]
#: (CableDyn's digitisation, validation/experiments/ndp_riser/thorsen2016_fig7_cv.csv); 0 from
#: 0.70 on (held beyond the last point).
THORSEN2016_CV = (
    (0.00, 0.352), (0.05, 0.484), (0.10, 0.599), (0.15, 0.701), (0.20, 0.788),
    (0.25, 0.860), (0.30, 0.917), (0.35, 0.959), (0.40, 0.987), (0.45, 1.001),
    (0.50, 0.976), (0.55, 0.823), (0.60, 0.532), (0.65, 0.102), (0.70, 0.0))


@dataclass(frozen=True)
class SynchronisationCoefficients:
    """One coefficient set of the synchronisation model [-] (see the module docstring).

    ``excitation``: C_v when ``cv_table`` is empty; ``cv_table``: ((A/D, C_v), ...) with A/D
    strictly increasing, read linearly and held beyond its ends; ``centre_frequency`` f_0 and
    ``half_band`` df of f D / U_n; ``inline_excitation`` C_vx (0: no in-line force);
    ``inline_alpha`` alpha in [0, 1); ``harmonic`` C_hh; ``drag_coefficient`` the C_D the set was
    fitted with (None: not part of the set); ``source`` the reference.
    """

    excitation: float
    centre_frequency: float
    half_band: float
    inline_excitation: float = 0.0
    inline_alpha: float = 0.15
    harmonic: float = 0.0
    cv_table: tuple[tuple[float, float], ...] = ()
    drag_coefficient: float | None = None
    source: str = ""

    def __post_init__(self) -> None:
        for name in ("excitation", "centre_frequency", "half_band", "inline_excitation",
                     "inline_alpha", "harmonic"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {v!r}")
        if not self.half_band < self.centre_frequency:
            raise ValueError(f"half_band {self.half_band} must be below centre_frequency "
                             f"{self.centre_frequency}: the band f_0 +- df must stay positive")
        if not self.inline_alpha < 1.0:
            raise ValueError(f"inline_alpha must be below 1, got {self.inline_alpha}")
        table = tuple((float(a), float(c)) for a, c in self.cv_table)
        object.__setattr__(self, "cv_table", table)
        if table:
            ad = np.array([a for a, _ in table])
            cv = np.array([c for _, c in table])
            if len(table) < 2 or np.any(np.diff(ad) <= 0) or ad[0] < 0:
                raise ValueError("cv_table needs two or more (A/D, C_v) points with A/D >= 0 "
                                 "strictly increasing")
            if not np.all(np.isfinite(cv)) or np.any(cv < 0):
                raise ValueError("cv_table: C_v must be finite and >= 0")

    def table_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(A/D, C_v) of the excitation as arrays (k,) [-]: the table, or one point (0, C_v)."""
        if self.cv_table:
            return (np.array([a for a, _ in self.cv_table]),
                    np.array([c for _, c in self.cv_table]))
        return np.zeros(1), np.array([self.excitation])


SETS: dict[str, SynchronisationCoefficients] = {
    "generic": SynchronisationCoefficients(
        0.8, 0.18, 0.08, inline_excitation=0.85, inline_alpha=0.15, drag_coefficient=1.2,
        source="generic set of the open riser codes (MoorDyn v2 defaults C_v 0.8, "
               "f_0 0.18 +- 0.08; in-line C_vx 0.85, alpha 0.15); blind to the tests here"),
    "ulveseter2019": SynchronisationCoefficients(
        0.85, 0.144, 0.064, inline_excitation=0.75, inline_alpha=0.15, harmonic=1.5,
        drag_coefficient=1.2,
        source="Ulveseter, Thorsen, Saevik & Larsen (2019), fitted to the NDP uniform-flow "
               "tests"),
    "andersen2024": SynchronisationCoefficients(
        1.28, 0.131, 0.066, drag_coefficient=1.16,
        source="Andersen et al. (2024b), fitted to the NDP sheared-flow tests (cross-flow "
               "only)"),
    "thorsen2016": SynchronisationCoefficients(
        THORSEN2016_CV[0][1], 0.18, 0.08, cv_table=THORSEN2016_CV,
        source="Thorsen, Saevik & Larsen (2016), J. Fluids Struct. 61, Fig. 7 C_v(A/D) "
               "(CableDyn's digitisation), band 0.10-0.26 (cross-flow only)"),
}

#: The names ``viv.coefficients`` takes: the sets and ``custom`` (the individual viv.* keys).
COEFFICIENT_SETS = (*SETS, "custom")

#: Drag amplification by VIV, ``viv.drag_amplification``: none; Chaplin et al. (2005a, Eq. 4)
#: on the in-line drag; Vandiver's on the whole drag (the wake oscillator's former option).
DRAG_AMPLIFICATIONS = ("none", "chaplin", "vandiver")


def excitation_at(amplitude: np.ndarray, table_ad: np.ndarray, table_cv: np.ndarray,
                  out: np.ndarray | None = None) -> np.ndarray:
    """C_v [-] at cross-flow amplitudes A/D (n,) [-]: linear in the table (k,) (k,), held
    beyond its ends (a one-point table is a constant)."""
    if table_ad.size == 1:
        res = np.full(np.shape(amplitude), table_cv[0])
    else:
        res = np.interp(amplitude, table_ad, table_cv)
    if out is None:
        return res
    out[...] = res
    return out


def chaplin_amplification(rms_over_d: np.ndarray) -> np.ndarray:
    """Chaplin et al. (2005a) Eq. 4: C_D,amp / C_D = 1 + 2.3 s + 1.7 s^2 [-] with s the RMS
    cross-flow amplitude over D, s = (A/D) / sqrt(2) (n,) [-]."""
    s = np.asarray(rms_over_d, float)
    return 1.0 + 2.3 * s + 1.7 * s * s


__all__ = ["SynchronisationCoefficients", "SETS", "COEFFICIENT_SETS", "DRAG_AMPLIFICATIONS",
           "THORSEN2016_CV", "excitation_at", "chaplin_amplification"]
