"""One-degree-of-freedom VIV harness: elastically mounted rigid cylinders in a uniform current,
free to move across it only, each driven by a wake model (for validation against free-vibration
measurements such as Khalak & Williamson, J. Fluids Struct. 13, 1999).

A bank of n independent cylinders, one per reduced velocity U_r = U / (f_n D), obeys::

    (m + m_a) Y_tt + c Y_t + k Y = f_wake - 1/2 rho_w C_D D w Y_t,   w = sqrt(U^2 + Y_t^2)

per unit length, with m = m* rho_w pi D^2 / 4 [kg/m], m_a = C_a rho_w pi D^2 / 4 [kg/m],
f_n = sqrt(k / (m + m_a)) / (2 pi) [Hz] the natural frequency in still water and
c = 2 zeta (m + m_a) 2 pi f_n [N s/m^2] (zeta defined with the added mass included). The drag
is Morison's on the velocity relative to the water (for the Facchinetti oscillator its
linearisation about Y_t = 0 is Facchinetti's fluid damping gamma Omega_f rho D^2). The wake
force is either

* ``facchinetti``: :class:`~riser_ros.model.viv.wake_oscillator.WakeOscillators`,
  f_wake = 1/4 rho_w U^2 D C_L0 q, or
* ``synchronisation``: :class:`~riser_ros.model.viv.synchronisation.SynchronisationBank`,
  f_wake = 1/2 rho_w D C_v w U cos(phi) across the relative flow (its in-line share acts on a
  cylinder held in-line, so it is dropped).

:func:`forced_shedding_frequency` drives the synchronisation model by a prescribed harmonic
motion instead, for its closed form: the shedding locks onto the motion while f D / U lies in
f_0 +- df, and outside drifts at Adler's mean rate.

The structure is the product's generalized-alpha :class:`~riser_ros.model.solver.integrator.
StepOperator`; the drag is evaluated explicitly at the predicted velocity v* = v_n +
(1 - af) dt a_n, and the wake at its predicted state, so the coupled step is second order in
dt (test/test_viv_single_dof.py measures it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..solver.integrator import AlphaParameters, StepOperator
from .coefficients import SynchronisationCoefficients
from .synchronisation import SynchronisationBank
from .wake_oscillator import WakeOscillators

MODELS = ("facchinetti", "synchronisation")


@dataclass
class Response:
    """Recorded cross-flow displacement ``y`` (n_t, n) [m] sampled every ``dt`` [s] of
    cylinders of diameter [m] and still-water natural frequency f_n [Hz], at the reduced
    velocities ``reduced_velocity`` (n,) [-]."""

    y: np.ndarray
    dt: float
    diameter: float
    natural_frequency: float
    reduced_velocity: np.ndarray

    def amplitude(self) -> np.ndarray:
        """A* = sqrt(2) RMS(Y - mean Y) / D (n,) [-], the amplitude of the harmonic with the
        same RMS."""
        yy = self.y - self.y.mean(axis=0)
        return math.sqrt(2.0) * np.sqrt((yy**2).mean(axis=0)) / self.diameter

    def frequency_ratio(self) -> np.ndarray:
        """f / f_n (n,) [-], f the peak of the Hann-windowed periodogram of Y (zero-padded 8x,
        parabolic interpolation of the peak bin)."""
        yy = self.y - self.y.mean(axis=0)
        n_t = yy.shape[0]
        w = np.hanning(n_t)[:, None]
        nfft = 8 * n_t
        p = np.abs(np.fft.rfft(yy * w, n=nfft, axis=0)) ** 2
        k = np.argmax(p[1:-1], axis=0) + 1
        cols = np.arange(p.shape[1])
        a, b, c = (np.log(p[k - 1, cols] + 1e-300), np.log(p[k, cols] + 1e-300),
                   np.log(p[k + 1, cols] + 1e-300))
        den = a - 2 * b + c
        shift = np.where(den != 0, 0.5 * (a - c) / np.where(den != 0, den, 1.0), 0.0)
        f = (k + shift) / (nfft * self.dt)
        return f / self.natural_frequency


class ElasticCylinders:
    """n independent 1-DOF cylinders (see the module docstring).

    Parameters: mass_ratio m* [-]; damping_ratio zeta [-]; reduced_velocity U_r (n,) [-];
    model: one of ``MODELS``; diameter D [m]; natural_frequency f_n [Hz] (in still water);
    drag_coefficient C_D [-]; added_mass_coefficient C_a [-]; water_density [kg/m^3];
    steps_per_period: dt = min(1 / f_n, D / (St U_max)) / steps_per_period, St = 0.2 [-];
    rho_inf [-]; seed; initial_displacement Y_0 [m] (at rest; the synchronisation model's
    running mean squares start at those of the free oscillation of amplitude Y_0, Y_0^2 / 2
    and (2 pi f_n Y_0)^2 / 2); wake: keyword parameters of the wake model (defaults below).
    The start is consistent: a_0 from the equation of motion at t = 0.
    """

    FACCHINETTI = dict(strouhal=0.2, eps=0.3, coupling=12.0, lift_coefficient=0.3,
                       initial_amplitude=0.1)
    SYNCHRONISATION = dict(excitation_coefficient=1.0, centre_frequency=0.18, half_band=0.08,
                           rms_periods=5.0)   # rms_periods: T_w in natural periods [-]

    def __init__(self, mass_ratio: float, damping_ratio: float, reduced_velocity, model: str,
                 diameter: float = 0.05, natural_frequency: float = 0.5,
                 drag_coefficient: float = 1.2, added_mass_coefficient: float = 1.0,
                 water_density: float = 1000.0, steps_per_period: int = 200,
                 rho_inf: float = 0.8, seed: int = 3, initial_displacement: float = 0.0,
                 **wake) -> None:
        if model not in MODELS:
            raise ValueError(f"model must be one of {MODELS}, got {model!r}")
        ur = np.atleast_1d(np.asarray(reduced_velocity, float))
        n = ur.size
        self.n, self.model = n, model
        self.reduced_velocity = ur
        self.diameter, self.natural_frequency = float(diameter), float(natural_frequency)
        self.rho, self.cd = float(water_density), float(drag_coefficient)
        area = math.pi * diameter**2 / 4
        mt = (mass_ratio + added_mass_coefficient) * water_density * area
        wn = 2 * math.pi * natural_frequency
        self.speed = ur * natural_frequency * diameter                  # U [m/s]
        t_min = min(1.0 / natural_frequency, diameter / (0.2 * float(self.speed.max())))
        self.dt = t_min / steps_per_period
        par = AlphaParameters.from_rho(rho_inf)
        ones = np.ones(n)
        self.op = StepOperator(sp.diags(mt * ones), sp.diags(2 * damping_ratio * wn * mt * ones),
                               sp.diags(mt * wn**2 * ones), sp.identity(n, format="csr"),
                               np.zeros((n, 2)), self.dt, par)
        tau = 1 - par.alpha_f
        if model == "facchinetti":
            p = {**self.FACCHINETTI, **wake}
            self.lift_coefficient = p.pop("lift_coefficient")
            self.wake = WakeOscillators(n, diameter, p["strouhal"], p["eps"], p["coupling"],
                                        1e-6, self.dt, tau, seed=seed,
                                        initial_amplitude=p["initial_amplitude"])
        else:
            p = {**self.SYNCHRONISATION, **wake}
            coefficients = SynchronisationCoefficients(
                p["excitation_coefficient"], p["centre_frequency"], p["half_band"])
            self.wake = SynchronisationBank(n, diameter, coefficients, water_density, self.dt,
                                            tau, p["rms_periods"] / natural_frequency,
                                            threshold_speed=1e-6, seed=seed)
        self._current = np.zeros((2, n))
        self._current[0] = self.speed
        self._pair = np.zeros((4, 2, n))     # scratch: relative flow, velocity, acceleration, y
        if model == "synchronisation":
            self.wake.set_ambient(self._current)
        else:
            self.wake.set_speed(self.speed)
        self.buf = np.zeros((2, 5 * n))
        b = self.buf[0]
        self.y, self.v, self.a, self.f = b[:n], b[n:2 * n], b[2 * n:3 * n], b[4 * n:]
        self._v0 = np.zeros(n)
        self._y0 = np.zeros(n)
        self._q = np.zeros(n)
        self.mt, self.k = mt, mt * wn**2
        self.steps = 0
        y0 = float(initial_displacement)
        if y0 != 0.0:
            self.y[:] = y0
            if model == "synchronisation":   # the free oscillation's mean squares
                self.wake.ms[0] = 0.5 * (wn * y0) ** 2
                self.wake.ms[1] = 0.5 * (wn * wn * y0) ** 2
        if model == "facchinetti":
            f0 = self.wake.lift_per_unit_length(self.rho, self.lift_coefficient)
        else:
            f0 = self._sync_force(np.zeros(n), predict=False)
        self.a[:] = (f0 - self.k * self.y) / mt

    def _sync_force(self, velocity: np.ndarray, predict: bool = True) -> np.ndarray:
        """The synchronisation force across the current (n,) [N/m] at a cross-flow velocity
        (n,) [m/s]."""
        rel = self._pair[0]
        rel[0], rel[1] = self.speed, -velocity
        return self.wake.force(rel, predict)[1]

    def step(self) -> None:
        """One coupled step of all cylinders."""
        v_star = self.v + self.op.predict * self.a
        w_star = np.sqrt(self.speed**2 + v_star**2)
        if self.model == "facchinetti":
            self.wake.predict_lift_variable(self._q)
            wake = self.wake.lift_per_unit_length(self.rho, self.lift_coefficient, self._q)
        else:
            wake = self._sync_force(v_star)
        self.f[:] = wake - 0.5 * self.rho * self.cd * self.diameter * (w_star * v_star)
        self._v0[:] = self.v
        self._y0[:] = self.y
        self.op.step(self.buf)
        if self.model == "facchinetti":
            self.wake.advance(self.v - self._v0)
        else:
            _, vel, acc, disp = self._pair
            vel[1] = (self.y - self._y0) / self.dt
            acc[1] = (self.v - self._v0) / self.dt
            disp[1] = self.y
            self.wake.advance(self._current, vel, acc, disp)
        self.steps += 1

    def run(self, duration: float, record: float) -> Response:
        """Step ``duration`` natural periods [-]; return the last ``record`` natural periods
        [-] of the cross-flow displacement."""
        period = 1.0 / self.natural_frequency
        steps = int(round(duration * period / self.dt))
        keep = int(round(record * period / self.dt))
        out = np.zeros((keep, self.n))
        for i in range(steps):
            self.step()
            j = i - (steps - keep)
            if j >= 0:
                out[j] = self.y
        return Response(out, self.dt, self.diameter, self.natural_frequency,
                        self.reduced_velocity.copy())


def lower_branch_frequency_ratio(mass_ratio: float) -> float:
    """Govardhan & Williamson (J. Fluid Mech. 420, 2000): f*_lower = sqrt((m* + 1) /
    (m* - 0.54)) [-], the lower-branch response frequency over the still-water natural
    frequency (m* > 0.54)."""
    return math.sqrt((mass_ratio + 1.0) / (mass_ratio - 0.54))


def synchronisation_end(reduced_velocity: np.ndarray, amplitude: np.ndarray,
                        threshold: float = 0.2) -> float:
    """The largest U_r [-] (of a sweep sorted by U_r) at which A* [-] exceeds ``threshold``
    (the end of the lower branch, where the amplitude drops), nan if none does."""
    above = np.nonzero(amplitude > threshold)[0]
    return float(reduced_velocity[above[-1]]) if above.size else math.nan


def forced_shedding_frequency(reduced_frequency: np.ndarray, coefficients:
                              SynchronisationCoefficients, amplitude: float = 0.01,
                              diameter: float = 0.05, speed: float = 1.0,
                              steps_per_period: int = 200, periods: float = 400.0,
                              record: float = 200.0, seed: int = 3) -> np.ndarray:
    """The mean shedding frequency f_s D / U [-] of a synchronisation model at a cylinder
    moved across the current as y = amplitude D sin(2 pi f t), for reduced frequencies
    f D / U (n,) [-]: the phase's advance over the last ``record`` nominal shedding periods
    D / (f_0 U) of ``periods``, over 2 pi and that time; dt = D / (f_0 U steps_per_period).
    The amplitude is in D [-], the speed in m/s, the diameter in m."""
    fr = np.atleast_1d(np.asarray(reduced_frequency, float))
    n = fr.size
    period = diameter / (coefficients.centre_frequency * speed)
    dt = period / steps_per_period
    bank = SynchronisationBank(n, diameter, coefficients, dt=dt, rms_window=5 * period,
                               threshold_speed=1e-6, seed=seed)
    current = np.zeros((2, n))
    current[0] = speed
    bank.set_ambient(current)
    omega = 2 * math.pi * fr * speed / diameter
    y_amp = amplitude * diameter
    steps = int(round(periods * steps_per_period))
    keep = int(round(record * steps_per_period))
    vel, acc, disp = np.zeros((2, n)), np.zeros((2, n)), np.zeros((2, n))
    angle = np.zeros(n)
    for i in range(steps):
        t0, t1 = i * dt, (i + 1) * dt
        y0, y1 = y_amp * np.sin(omega * t0), y_amp * np.sin(omega * t1)
        v0, v1 = y_amp * omega * np.cos(omega * t0), y_amp * omega * np.cos(omega * t1)
        vel[1], acc[1], disp[1] = (y1 - y0) / dt, (v1 - v0) / dt, y1
        c0, s0 = bank.phase[0].copy(), bank.phase[1].copy()
        bank.advance(current, vel, acc, disp)
        if i >= steps - keep:   # the phase's advance, unwrapped step by step
            angle += np.arctan2(bank.phase[1] * c0 - bank.phase[0] * s0,
                                bank.phase[0] * c0 + bank.phase[1] * s0)
    return angle / (2 * math.pi * keep * dt) * diameter / speed
