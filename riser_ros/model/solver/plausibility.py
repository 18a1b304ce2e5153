"""Plausibility of a finite state: what the small-displacement elastic model cannot represent.

A state can be finite and still absurd (a top tension of 1e300 N gives w = 5e294 m). The node
treats such a state as a failure, like a non-finite one: it is not published, the model resets
to the static state and /diagnostics reports ERROR. Absurd: a displacement larger than the
riser's length, or a fibre stress (either side of the wall, |T_w / A_s| + |M| D_s / (2 I))
beyond the wall's yield stress. No ROS here.
"""

from __future__ import annotations

import numpy as np

from ..structure.effective_tension import LineProperties

__all__ = ["implausibility"]


def implausibility(props: LineProperties, displacement: np.ndarray, wall_tension: np.ndarray,
                   moments: np.ndarray) -> str | None:
    """Why a finite state is physically absurd, or None if it is plausible.

    props: the line's properties; displacement (n, 3) [m]; wall_tension (n,) [N]; moments
    (n, 2) [N m]."""
    d = float(np.max(np.abs(displacement))) if np.size(displacement) else 0.0
    if d > props.length:
        return (f"implausible state: a displacement of {d:.6g} m, larger than the riser's "
                f"length {props.length:.6g} m")
    sigma = (np.abs(np.asarray(wall_tension, float)) / props.wall_area
             + np.hypot(moments[:, 0], moments[:, 1]) * (0.5 * props.structural_diameter
                                                         / props.second_moment))
    s = float(np.max(sigma)) if sigma.size else 0.0
    if s > props.yield_stress:
        return (f"implausible state: a fibre stress of {s:.6g} Pa, beyond the yield stress "
                f"riser.yield_stress = {props.yield_stress:.6g} Pa")
    return None
