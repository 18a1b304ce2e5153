"""A top tension that varies in time, the top tensioner's spring, and the axial strain fed
back into the tension (docs/physics.md, "Tension that varies").

The tensioner's wall top tension is T_top(t) = T_top + dT sin(2 pi t / T_p) + k_s dL(t)
(``riser.tension_amplitude`` dT [N], ``riser.tension_period`` T_p [s]; with ``riser.top_spring``
k [N/m], dL = 1/2 int (u_z^2 + v_z^2) dz the geometric shortening of the bowed riser [m] and k_s
= (1/k + L/EA)^-1 the spring in series with the riser's axial compliance,
:func:`~riser_ros.model.structure.statics.series_stiffness`). The matrices are factored at a
built tension T_b; each step the change is carried explicitly at t_{n+1-af}, as a flow ramp is
(:func:`~riser_ros.model.structure.dynamic_system.flow_change_force`):

- the axial bar's top load gets T_top(t) - T_b;
- the transverse planes get -K_g(dT_e) (u* + a1 v*), the geometric stiffness of the tension
  change (with its stiffness-proportional Rayleigh share a1) acting on the predicted state
  u* = u_n + tau v_n + tau^2/2 a_n, v* = v_n + tau a_n, tau = (1 - af) dt: second order in dt
  (into the step's constant DOF loads).

dT_e is T_top(t) - T_b all along the riser (the bar passes a top-load change on at once; its
first natural frequency is far above the transverse ones), or, with ``riser.axial_tension_
feedback``, the dynamic axial strain per element EA (w*_z - w_b,z), w_b the static bar under
T_b: the bar then carries the tension change with its own dynamics, and any axial motion
(a step of the top tension rings the bar) modulates the transverse stiffness. With the
feedback the bar's own compliance is in the model, so the spring load is k (dL* - (w*_N -
w_0,N)), w_0 the static bar under T_top, instead of k_s dL*. dL* is that of the predicted
state u*, 1/2 sum_p u*_p^T K_g(1) u*_p.

The matrices are refactored at T_top(t) when |T_top(t) - T_b| passes :data:`TENSION_REBUILD`
of the smallest effective tension, a refactor costing about 70 steps.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..solver.integrator import csr_matvec_add
from ..structure import elements as el
from ..structure.statics import geometric_shortening, series_stiffness

if TYPE_CHECKING:
    from ..config import Config
    from ..solver.simulator import Simulator

#: Refactor when the top tension has moved this fraction of the smallest effective tension
#: from the tension the matrices hold (see docs/physics.md for the choice).
TENSION_REBUILD = 0.25


def configured(config: "Config") -> bool:
    """Whether a config asks for a varying top tension, a top spring or the axial feedback."""
    r = config.riser
    return r.tension_amplitude > 0.0 or r.top_spring > 0.0 or r.axial_tension_feedback


def _slope_operator(riser) -> tuple[sp.csr_matrix, np.ndarray]:
    """(S, wh): S (n_el n_g, n_t) [1/m or -] the slope u' of the transverse DOFs at the Gauss
    points, wh (n_el n_g,) [m] the quadrature weights times h, so K_g(T) = S^T diag(wh T_g) S."""
    _, d1, _ = el.hermite(el.GAUSS_XI, riser.h)           # (n_el, n_g, 4)
    n_el, n_g = d1.shape[:2]
    rows = np.repeat(np.arange(n_el * n_g), 4)
    cols = (2 * np.arange(n_el)[:, None, None] + np.arange(4)[None, None, :]).repeat(n_g, 1)
    full = sp.csr_matrix((d1.ravel(), (rows, cols.ravel())),
                         shape=(n_el * n_g, 2 * riser.n_nodes))
    keep = np.setdiff1d(np.arange(2 * riser.n_nodes), [0, 2 * riser.n_nodes - 2])
    wh = (el.GAUSS_W[None, :] * riser.h[:, None]).ravel()
    return sp.csr_matrix(full[:, keep]), wh


class TensionVariation:
    """The load hook of a varying top tension and of the axial feedback (module docstring).

    It adds its corrections to the step's DOF loads ``sim.dof_force`` (zeroed by the step
    before the hooks run), so it composes with any other hook in any order.
    """

    adds_dof_loads = True

    def __init__(self, sim: "Simulator") -> None:
        r = sim.config.riser
        self.amplitude = r.tension_amplitude
        self.omega = 2.0 * math.pi / r.tension_period
        self.feedback = r.axial_tension_feedback
        #: the spring's stiffness on dL [N/m]: in series with L/EA, or k with the feedback
        self.spring = (r.top_spring if self.feedback else series_stiffness(sim.riser))
        self._tau = (1.0 - sim.params.alpha_f) * sim.dt
        self._coef = np.zeros((1, 3))
        self._x = np.zeros((2, 1, sim.riser.n_t))
        self._x_flat = self._x.reshape(-1)               # a view: both planes' x
        self._dof_flat = sim.dof_force.reshape(-1)       # a view: the step's DOF loads
        self._refactor_due = False
        self._op = None
        self._w0_top = 0.0
        self._setup(sim)

    def set_variation(self, amplitude: float, period: float) -> None:
        """New dT [N] and T_p [s] (validated by the simulator); the phase 2 pi t / T_p is of the
        simulated time t."""
        self.amplitude, self.omega = float(amplitude), 2.0 * math.pi / float(period)

    def top_tension(self, sim: "Simulator", t: float) -> float:
        """T_top(t) [N] at simulated time t [s] about the applied T_top, the spring's share
        from the present state."""
        return (sim.top_tension + self.amplitude * math.sin(self.omega * t)
                + self._spring_load(self._w3[:, 0], self._axial[0]))

    def _spring_load(self, u: np.ndarray, w: np.ndarray) -> float:
        """The spring's share of the top tension [N] for transverse DOFs (2, n_t) [m, rad] and
        axial DOFs (n_a,) [m]."""
        if not self.spring:
            return 0.0
        dl = geometric_shortening(self._riser, u.T)
        if self.feedback:
            dl -= float(w[-1]) - self._w0_top
        return self.spring * dl

    # -- matrices ----------------------------------------------------------------------------
    def _setup(self, sim: "Simulator") -> None:
        """Matrices of the present riser (again after a change of coefficients)."""
        r = sim.riser
        self._riser = r
        #: y += -K_g(1) x for both planes in one product: x (2 n_t,) [m, rad], the two planes
        #: one after the other, onto y (2 n,) [N], the flattened (2, n) DOF loads
        kg = -sp.csr_matrix(r.geometric_unit)
        rows = sp.vstack([kg, sp.csr_matrix((sim.n - r.n_t, r.n_t))], format="csr")
        self._kg = csr_matvec_add(sp.block_diag([rows, rows], format="csr"))
        self._slope, self._wh = _slope_operator(r)
        self._ng = el.GAUSS_W.size
        n_el, ea, h = r.n_elements, r.props.axial_stiffness, r.h
        diff = sp.diags([-np.ones(n_el), np.ones(n_el)], [0, 1],
                        shape=(n_el, r.n_nodes)).tocsr()
        #: EA dw/dz per element (n_el,) [N] from the axial DOFs w_1..w_N (w_0 = 0)
        self._strain = sp.csr_matrix(sp.diags(ea / h) @ diff[:, 1:])
        self._refresh(sim)

    def _refresh(self, sim: "Simulator") -> None:
        """The matrices now built: their tension T_b, the Rayleigh share a1, the static bar
        under T_b, the refactor threshold."""
        self._op = sim.op
        self._built = sim.built_top_tension
        self._mean = sim.top_tension
        a1, tau = sim.rayleigh_a1, self._tau
        self._c = (1.0, tau + a1, 0.5 * tau * tau + a1 * tau)   # x = u + c1 v + c2 a
        self._threshold = TENSION_REBUILD * float(sim.built_effective_tension.min())
        r = self._riser
        if self.feedback:
            w_ref = spla.spsolve(r.axial_stiffness.tocsc(), r.axial_load(self._built))
            self._t_ref = self._strain @ np.atleast_1d(w_ref)
            w_top = spla.spsolve(r.axial_stiffness.tocsc(), r.axial_load(self._mean))
            self._w0_top = float(np.atleast_1d(w_top)[-1])
        n, nt = sim.n, r.n_t
        w3 = sim.buf[:, :3 * n].reshape(2, 3, n)
        self._w3 = w3[:, :, :nt]
        self._axial = w3[0, :, nt:]      # (3, n_a): w, w_t, w_tt

    def inputs_changed(self, sim: "Simulator", changed: frozenset[str]) -> None:
        if "coefficients" in changed:
            self._setup(sim)
        else:
            self._refresh(sim)

    # -- the step ---------------------------------------------------------------------------
    def _feedback_tension(self, axial: np.ndarray) -> np.ndarray:
        """EA (w_z - w_b,z) per element (n_el,) [N] for axial DOFs (n_a,) [m]."""
        return self._strain @ axial - self._t_ref

    def _predicted_change(self, sim: "Simulator") -> float:
        """T_top(t_{n+1-af}) - T_b [N], the spring's share at the predicted state."""
        d = (self._mean + self.amplitude * math.sin(self.omega * (sim.time + self._tau))
             - self._built)
        if self.spring:
            tau = self._tau
            w3, ax = self._w3, self._axial
            u = w3[:, 0] + tau * w3[:, 1] + 0.5 * tau * tau * w3[:, 2]
            d += self._spring_load(u, ax[0] + tau * ax[1] + 0.5 * tau * tau * ax[2])
        return d

    def before_solve(self, sim: "Simulator", force: np.ndarray) -> None:
        """At t_{n+1-af}: the top-load change into the axial bar, -K_g(dT_e) on the predicted
        state into the transverse constant loads."""
        if sim.op is not self._op:
            self._refresh(sim)
        d = self._predicted_change(sim)
        fc = sim.dof_force
        fc[0, -1] += d
        self._refactor_due = abs(d) > self._threshold
        c0, c1, c2 = self._c
        coef, x = self._coef, self._x
        if not self.feedback:      # x = d (u* + a1 v*)
            coef[0, 0], coef[0, 1], coef[0, 2] = d * c0, d * c1, d * c2
            np.matmul(coef, self._w3, out=x)
            self._kg(self._x_flat, self._dof_flat)
            return
        w, tau = self._axial, self._tau
        te = self._feedback_tension(w[0] + tau * w[1] + 0.5 * tau * tau * w[2])
        coef[0, 0], coef[0, 1], coef[0, 2] = c0, c1, c2
        np.matmul(coef, self._w3, out=x)
        fc[:, :x.shape[2]] -= self._geometric_force(te, x[:, 0])

    def _geometric_force(self, te: np.ndarray, x: np.ndarray) -> np.ndarray:
        """K_g(dT) x (2, n_t) [N] for dT per element (n_el,) [N], x (2, n_t) [m, rad]."""
        s = self._slope @ x.T                                  # (n_el n_g, 2) slopes
        s *= (self._wh * np.repeat(te, self._ng))[:, None]
        return (self._slope.T @ s).T

    def dof_load(self, sim: "Simulator") -> np.ndarray:
        """-K_g(dT_e(t_n)) (u_n + a1 v_n) (n, 2) [N] on all DOFs, with the bar's top-load
        change (for the consistent acceleration at a start or an input jump)."""
        a1 = self._c[1] - self._tau
        x = self._w3[:, 0] + a1 * self._w3[:, 1]
        d = self.top_tension(sim, sim.time) - self._built
        te = self._feedback_tension(self._axial[0]) if self.feedback else \
            np.full(self._riser.n_elements, d)
        out = np.zeros((sim.n, 2))
        out[:x.shape[1]] = -self._geometric_force(te, x).T
        out[-1, 0] += d
        return out

    def after_solve(self, sim: "Simulator") -> None:
        """Refactor when the change passed the threshold."""
        if self._refactor_due:
            self._refactor_due = False
            sim.refactor(self.top_tension(sim, sim.time + self._tau))

    # -- outputs ----------------------------------------------------------------------------
    def kernel_terms(self, sim: "Simulator") -> tuple[np.ndarray, tuple | None]:
        """What the compiled step (solver/compiled_step.py) reads of this hook: parameters (12,)
        (mean and amplitude [N], omega [rad/s], the tension the matrices were built at [N], tau
        [s], the refactor threshold [N], the three load coefficients, the feedback flag, the
        spring's stiffness on dL [N/m], the static bar's top under T_top [m]) and,
        with the axial feedback, its matrices (strain, t_ref, slope, wh); None without."""
        if sim.op is not self._op:
            self._refresh(sim)
        c0, c1, c2 = self._c
        params = np.array([self._mean, self.amplitude, self.omega, self._built, self._tau,
                           self._threshold, c0, c1, c2, 1.0 if self.feedback else 0.0,
                           self.spring, self._w0_top])
        matrices = (self._strain, self._t_ref, self._slope, self._wh) if self.feedback else None
        return params, matrices

    def refactor_now(self, sim: "Simulator") -> None:
        """The compiled step found the tension beyond the refactor threshold: refactor."""
        self._refactor_due = True
        self.after_solve(sim)

    def tension_change(self, sim: "Simulator") -> np.ndarray | float:
        """T_e(t) - T_e,b at the present time: a scalar [N], or with the feedback per node
        (n_nodes,) [N] (the mean of the adjacent elements' EA w_z - EA w_b,z)."""
        if not self.feedback:
            return self.top_tension(sim, sim.time) - self._built
        te = self._feedback_tension(self._axial[0])
        out = np.empty(te.size + 1)
        out[0], out[-1] = te[0], te[-1]
        out[1:-1] = 0.5 * (te[:-1] + te[1:])
        return out
