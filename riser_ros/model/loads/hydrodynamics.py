"""Current inputs and Morison loads in the horizontal plane (docs/physics.md §6).

Nodal currents ``(n, 2)`` [m/s] (c_x, c_y) for outputs and the VIV oscillators, and their
in-line directions (:func:`inline_directions`: the frame of the VIV loads and of the response
statistics); the loads use the current as given (:mod:`.current_field`). Drag per unit length is
f_D = 1/2 rho_w C_D D_o |V_r| V_r with V_r = c - (u_t, v_t), coupled in x and y.
"""

from __future__ import annotations

import math

import numpy as np

#: Largest current speed accepted from any input [m/s]; beyond it an input is absurd.
MAX_CURRENT_SPEED = 10.0


class CurrentError(ValueError):
    """A current input that is non-finite, of the wrong shape or out of range; ``reason`` is
    the rejection reason (one of :data:`~riser_ros.model.solver.input_guard.REASONS`)."""

    def __init__(self, text: str, reason: str = "invalid") -> None:
        super().__init__(text)
        self.reason = reason


def check_current_speed(speed: float, what: str = "current") -> None:
    """:class:`CurrentError` (reason ``absurd_current``) unless 0 <= ``speed`` <=
    :data:`MAX_CURRENT_SPEED` [m/s]; the one current-speed limit of every input."""
    if not 0.0 <= speed <= MAX_CURRENT_SPEED:
        raise CurrentError(f"{what} speed {speed:.6g} m/s outside [0, {MAX_CURRENT_SPEED:g}] "
                           f"m/s", "absurd_current")


def drag_factor(water_density: float, drag_coefficient: float, diameter: float) -> float:
    """k = 1/2 rho_w C_D D_o [kg/m^2], so that f_D = k |V_r| V_r [N/m]."""
    return 0.5 * water_density * drag_coefficient * diameter


def drag_force(k: float | np.ndarray, v_rel: np.ndarray) -> np.ndarray:
    """Morison drag (n, 2) [N/m] for relative velocities v_rel (n, 2) [m/s]."""
    speed = np.hypot(v_rel[:, 0], v_rel[:, 1])
    return (np.asarray(k) * speed)[:, None] * v_rel


def vandiver_amplification(a_rms_over_d: np.ndarray) -> np.ndarray:
    """Vandiver's drag amplification C_D / C_D0 = 1 + 1.043 (2 A_rms / D)^0.65 [-]."""
    return 1.0 + 1.043 * np.power(2.0 * np.maximum(a_rms_over_d, 0.0), 0.65)


def inline_directions(current: np.ndarray) -> np.ndarray:
    """Unit in-line directions (n, 2) [-] of a nodal current (n, 2) [m/s]: the local current
    direction, or, where the current is zero, that of the speed-weighted mean current (x if
    there is none). The cross-flow direction is (-e_y, e_x)."""
    c = np.asarray(current, dtype=float)
    if c.ndim != 2 or c.shape[1] != 2:
        raise ValueError(f"current of shape {c.shape}: expected (n, 2)")
    speed = np.hypot(c[:, 0], c[:, 1])
    e = c / np.where(speed > 0, speed, 1.0)[:, None]
    still = speed == 0
    if np.any(still):
        mean = c.sum(axis=0)
        norm = math.hypot(mean[0], mean[1])
        e[still] = mean / norm if norm > 0 else np.array([1.0, 0.0])
    return e


def configured_current(config, z: np.ndarray):
    """The :class:`~riser_ros.model.loads.current_field.CurrentField` of a config's ``current``
    section (its profile if given) on the riser of nodes z (n,) [m]; raises
    :class:`CurrentError` for a bad one. Nodal values: ``.values(z)`` (n, 2) [m/s]."""
    from .current_field import configured_field  # the field builds on this module
    return configured_field(config, float(np.asarray(z)[-1]))
