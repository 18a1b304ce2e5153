"""The wake oscillator against one-degree-of-freedom closed forms (docs/physics.md §10, §12).

The harness couples the product's :class:`WakeOscillators` to the product's generalized-alpha
:class:`StepOperator` for a bank of independent 1-DOF cylinders

    (m + m_a) Y_tt + (2 xi omega_s (m + m_a) + gamma Omega_f rho D^2) Y_t + k Y = f_L,

the damping including Facchinetti's linearised fluid damping gamma Omega_f rho D^2 (gamma =
C_D / (4 pi St)), exactly as in the closed form. Dividing by (m + m_a) Omega_f^2 D gives the
paper's y'' + lambda y' + delta^2 y = M q with lambda = 2 xi delta + gamma / mu and
M = C_L0 / (16 pi^2 St^2 mu), mu = (m + m_a) / (rho D^2).

Skop-Griffin parameter (Facchinetti et al. 2004, §4.3): S_G = 2 pi^3 St^2 xi mu. At tuning
(delta = 1) the harmonic balance y_0 = (2 M / lambda) sqrt(1 + A M / (eps lambda)) depends on
xi and mu only through lambda mu = 2 xi mu + gamma = S_G / (pi^3 St^2) + gamma, so for a given
S_G we pick mu = 10 and xi = S_G / (2 pi^3 St^2 mu).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.integrate import solve_ivp
from scipy.signal import periodogram

from riser_ros.model.solver.integrator import AlphaParameters, StepOperator
from riser_ros.model.viv.wake_oscillator import WakeOscillators

ST, CL0, EPS, A_COUPLING, RHO, D, CD = 0.2, 0.3, 0.3, 12.0, 1000.0, 0.028, 1.2
U = 0.5                                    # [m/s]
OMEGA_F = 2 * math.pi * ST * U / D         # [rad/s]
PERIOD = 2 * math.pi / OMEGA_F             # [s]
K_LIFT = 0.25 * RHO * U**2 * D * CL0       # f_L / q [N/m]
GAMMA = CD / (4 * math.pi * ST)


class Cylinders:
    """n independent 1-DOF cylinders with the mass ratio mu (n,), damping ratio xi (n,) and
    frequency ratio delta = omega_s / Omega_f (n,), each with its own wake oscillator."""

    def __init__(self, mu, xi, delta, steps_per_period: int = 200, rho_inf: float = 0.8,
                 q0: float | None = None) -> None:
        mu, xi, delta = np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, float))
                                              for a in (mu, xi, delta)))
        n = mu.size
        self.n = n
        mt = mu * RHO * D**2
        ws = delta * OMEGA_F
        c = 2 * xi * ws * mt + GAMMA * OMEGA_F * RHO * D**2
        self.dt = PERIOD / steps_per_period
        par = AlphaParameters.from_rho(rho_inf)
        self.op = StepOperator(sp.diags(mt), sp.diags(c), sp.diags(mt * ws**2),
                               sp.identity(n, format="csr"), np.zeros((n, 2)), self.dt, par)
        self.osc = WakeOscillators(n, D, ST, EPS, A_COUPLING, 0.01, self.dt,
                                   1 - par.alpha_f, seed=3, initial_amplitude=0.1)
        self.osc.set_speed(np.full(n, U))
        if q0 is not None:
            self.osc.q[:] = q0
        self.buf = np.zeros((2, 5 * n))
        b = self.buf[0]
        self.y, self.v, self.f = b[:n], b[n:2 * n], b[4 * n:]
        b[2 * n:3 * n] = K_LIFT * self.osc.q / mt      # consistent initial acceleration
        self._qs, self._v0, self._dv = np.zeros(n), np.zeros(n), np.zeros(n)
        self.mt, self.c, self.k = mt, c, mt * ws**2

    def step(self) -> None:
        self.osc.predict_lift_variable(self._qs)
        np.multiply(self._qs, K_LIFT, out=self.f)
        self._v0[:] = self.v
        self.op.step(self.buf)
        np.subtract(self.v, self._v0, out=self._dv)
        self.osc.advance(self._dv)

    def run(self, periods: float, record_last: float = 0.0) -> np.ndarray:
        """Step ``periods`` shedding periods; return y / D (n_rec, n) of the last
        ``record_last`` periods."""
        steps = int(round(periods * PERIOD / self.dt))
        keep = int(round(record_last * PERIOD / self.dt))
        out = np.zeros((keep, self.n))
        for i in range(steps):
            self.step()
            j = i - (steps - keep)
            if j >= 0:
                out[j] = self.y / D
        return out


def harmonic_balance_y0(s_g: float) -> float:
    """Facchinetti's y_0 at delta = 1 for a Skop-Griffin parameter [-] (via lambda mu)."""
    lam_mu = s_g / (math.pi**3 * ST**2) + GAMMA
    m_over_lam = CL0 / (16 * math.pi**2 * ST**2 * lam_mu)
    return 2 * m_over_lam * math.sqrt(1 + A_COUPLING * m_over_lam / EPS)


def test_tuned_amplitude_matches_harmonic_balance():
    s_g = np.array([0.01, 0.1, 1.0, 10.0])
    mu = 10.0
    xi = s_g / (2 * math.pi**3 * ST**2 * mu)
    y = Cylinders(mu, xi, 1.0).run(300, record_last=50)
    amplitude = 0.5 * (y.max(axis=0) - y.min(axis=0))
    expected = np.array([harmonic_balance_y0(s) for s in s_g])
    print("S_G", s_g, "y0 numeric", amplitude, "harmonic balance", expected)
    np.testing.assert_allclose(amplitude, expected, rtol=0.05)


def test_lock_in_band():
    """Response frequency follows the structure inside the lock-in band (U_r ~ 1/St) and the
    Strouhal frequency well outside it (mu = 10, S_G = 0.1)."""
    u_r = np.array([2.0, 3.0, 4.0, 4.5, 5.0, 5.5, 6.0, 6.5, 7.0, 8.0, 10.0, 12.0])
    delta = 1.0 / (ST * u_r)
    mu = 10.0
    xi = 0.1 / (2 * math.pi**3 * ST**2 * mu)
    cyl = Cylinders(mu, xi, delta)
    y = cyl.run(400, record_last=200)
    f, p = periodogram(y - y.mean(axis=0), fs=1 / cyl.dt, window="hann",
                       nfft=8 * y.shape[0], axis=0)
    f_resp = f[np.argmax(p, axis=0)]
    f_s = delta / PERIOD
    f_st = 1.0 / PERIOD
    amp = 0.5 * (y.max(axis=0) - y.min(axis=0))
    print("\n  U_r   f/f_s  f_St/f_s  y0/D")
    for i in range(u_r.size):
        print(f"  {u_r[i]:5.2f} {f_resp[i] / f_s[i]:6.3f} {f_st / f_s[i]:7.3f} {amp[i]:7.4f}")
    lock = (u_r >= 4.5) & (u_r <= 6.5)
    np.testing.assert_allclose(f_resp[lock] / f_s[lock], 1.0, atol=0.03)
    outside = (u_r <= 3.0) | (u_r >= 10.0)
    np.testing.assert_allclose(f_resp[outside] / f_st, 1.0, atol=0.06)
    assert np.all(np.abs(f_resp[outside] / f_s[outside] - 1.0) > 0.35)
    # locked-in amplitudes are an order of magnitude above the unlocked ones
    assert amp[lock].min() > 8 * amp[outside].max()


def _reference_state(t_end: float, mt: float, c: float, k: float, q0: float) -> np.ndarray:
    def rhs(_t, s):
        y, yt, q, qt = s
        ytt = (K_LIFT * q - c * yt - k * y) / mt
        return [yt, ytt, qt,
                -EPS * OMEGA_F * (q * q - 1) * qt - OMEGA_F**2 * q + A_COUPLING / D * ytt]
    sol = solve_ivp(rhs, (0.0, t_end), [0.0, 0.0, q0, 0.0], method="DOP853", rtol=1e-12,
                    atol=1e-14)
    return sol.y[:, -1]


@pytest.mark.parametrize("rho_inf", [0.8, 1.0])
def test_coupled_scheme_is_second_order(rho_inf):
    """Halving dt divides the error of (Y, Y_t, q, q_t) at t = 15 shedding periods by 4."""
    periods = 15
    errors = []
    for spp in (100, 200, 400):
        cyl = Cylinders(3.0, 0.01, 1.0, steps_per_period=spp, rho_inf=rho_inf, q0=0.1)
        cyl.run(periods)
        state = np.array([cyl.y[0], cyl.v[0], cyl.osc.q[0], cyl.osc.q_t[0]])
        ref = _reference_state(periods * PERIOD, cyl.mt[0], cyl.c[0], cyl.k[0], 0.1)
        errors.append(np.abs(state - ref) / np.abs(ref))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    print("errors", np.array(errors), "ratios", ratios)
    assert np.all(ratios > 3.5) and np.all(ratios < 4.6)
    assert np.all(errors[1] < 0.03)   # at dt = T_s / 200


def test_free_oscillator_limit_cycle():
    """Uncoupled (A = 0) van der Pol: limit-cycle amplitude 2 (1 + O(eps^2)) at Omega_f."""
    dt = PERIOD / 200
    osc = WakeOscillators(1, D, ST, EPS, 0.0, 0.01, dt, seed=1, initial_amplitude=0.5)
    osc.set_speed(np.array([U]))
    zero = np.zeros(1)
    n = int(round(100 * PERIOD / dt))
    q = np.zeros(n)
    for i in range(n):
        osc.advance(zero)
        q[i] = osc.q[0]
    last = q[-int(20 * PERIOD / dt):]
    assert 0.5 * (last.max() - last.min()) == pytest.approx(2.0, rel=0.01)
    crossings = np.flatnonzero((last[:-1] < 0) & (last[1:] >= 0))
    period = np.diff(crossings).mean() * dt
    # van der Pol period grows by eps^2 / 16 to second order
    assert period == pytest.approx(PERIOD * (1 + EPS**2 / 16), rel=0.003)


def test_threshold_switching_and_seeding():
    osc = WakeOscillators(4, D, ST, EPS, A_COUPLING, 0.05, 1e-3, seed=5,
                          initial_amplitude=0.2)
    osc.set_speed(np.array([0.0, 0.04, 0.3, 0.6]))
    assert np.array_equal(osc.active, [False, False, True, True])
    assert np.all(osc.q[:2] == 0.0) and np.all(np.abs(osc.q[2:]) <= 0.2)
    expected = 0.2 * np.random.default_rng(5).uniform(-1.0, 1.0, 2)
    assert np.array_equal(osc.q[2:], expected)
    np.testing.assert_allclose(osc.omega[2:], 2 * math.pi * ST * np.array([0.3, 0.6]) / D)
    for _ in range(50):
        osc.advance(np.full(4, 1e-3))      # forcing is ignored where off
    assert np.all(osc.q[:2] == 0.0) and np.all(osc.q_t[:2] == 0.0)
    assert np.all(osc.lift_per_unit_length(RHO, CL0)[:2] == 0.0)
    osc.set_speed(np.array([0.0, 0.0, 0.0, 0.6]))
    assert osc.q[2] == 0.0 and osc.q_t[2] == 0.0 and osc.q[3] != 0.0
    assert osc.shedding_period_min == pytest.approx(D / (ST * 0.6))


@pytest.mark.parametrize("kwargs, match", [
    ({"n": 0}, "positive integer"), ({"diameter": -1.0}, "diameter"),
    ({"dt": float("nan")}, "dt"), ({"coupling": -1.0}, "coupling"),
    ({"predict_fraction": 1.5}, "predict_fraction")])
def test_bad_parameters_raise(kwargs, match):
    args = dict(n=2, diameter=D, strouhal=ST, eps=EPS, coupling=A_COUPLING,
                threshold_speed=0.05, dt=1e-3)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        WakeOscillators(**args)


def test_bad_speed_raises():
    osc = WakeOscillators(2, D, ST, EPS, A_COUPLING, 0.05, 1e-3)
    with pytest.raises(ValueError, match="shape"):
        osc.set_speed(np.zeros(3))
    with pytest.raises(ValueError, match="finite"):
        osc.set_speed(np.array([0.1, np.nan]))
