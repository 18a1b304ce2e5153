"""The discretised riser: mesh, element matrices assembled over the free DOFs, tension profile.

DOF layout. Transverse, one plane: nodes i = 0..N carry (u_i, u_z,i); the pinned ends remove
u_0 and u_N, leaving ``n_t = 2 N`` free DOFs ordered (u_z,0, u_1, u_z,1, ..., u_{N-1},
u_z,{N-1}, u_z,N): u_i sits at index 2 i - 1. The x and y planes have identical matrices.
Axial: w_1..w_N (w_0 = 0), ``n_a = N`` DOFs. All matrices are sparse (CSR) and banded.

The analyses of a riser (:mod:`.modes`, :mod:`.statics`, :mod:`.outputs`) take a :class:`Riser`
and import this module for type checking only, so :meth:`Riser.static_state` and
:meth:`Riser.natural_frequencies` can call them without an import cycle.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..loads.hydrodynamics import configured_current
from . import elements as el
from .effective_tension import LineProperties, effective_tension, wall_tension
from .modes import DENSE_EIG_LIMIT, compute_modes
from .statics import StaticState, solve_static

if TYPE_CHECKING:
    from ..config import Config


class DivergenceError(ValueError):
    """The internal flow speed is at or beyond divergence (static buckling by the flow)."""


class Riser:
    """A riser built from a :class:`Config`: mesh, properties and assembled matrices.

    Attributes: ``z`` node elevations (n_nodes,) [m]; ``h`` element lengths (n_el,) [m];
    ``props`` :class:`LineProperties`; transverse ``mass`` [kg], ``bending`` [N/m],
    ``load`` (n_t, n_nodes) [m] mapping nodal load intensities [N/m] to consistent loads [N];
    ``curvature`` (n_nodes, n_t) [1/m] giving nodal curvature from the DOFs; axial
    ``axial_mass``, ``axial_stiffness``.
    """

    def __init__(self, config: Config) -> None:
        self.config = config
        self.props = LineProperties.from_config(config)
        n_el = config.solver.n_elements
        self.n_elements = n_el
        self.n_nodes = n_el + 1
        self.z = np.linspace(0.0, self.props.length, self.n_nodes)
        self.h = np.diff(self.z)
        self.n_t = 2 * n_el
        self.n_a = n_el
        self.u_index = np.arange(1, self.n_t - 1, 2)  # free index of u_1..u_{N-1}
        full = 2 * self.n_nodes
        self._free = np.setdiff1d(np.arange(full), [0, full - 2])
        ones = np.ones(n_el)
        p = self.props
        self.mass = self._reduce(el.assemble(el.beam_mass(self.h, p.transverse_mass * ones),
                                             2, self.n_nodes))
        self.bending = self._reduce(el.assemble(el.beam_bending(self.h, p.bending_stiffness * ones),
                                                2, self.n_nodes))
        self.gyroscopic_unit = self._reduce(el.assemble(el.beam_gyroscopic(self.h, ones), 2,
                                                   self.n_nodes))
        #: int N'^T N' [1/m] and int N^T N' [-] on the free DOFs: geometric stiffness of a unit
        #: tension and Coriolis matrix of a unit 2 m_i U
        self.geometric_unit = self.geometric(np.ones(self.n_nodes))
        load = el.assemble_rect(el.beam_linear_load(self.h), 2, 1, self.n_nodes)
        self.load = sp.csr_matrix(load[self._free, :])
        self.curvature = self._curvature_matrix()
        amask = np.arange(1, self.n_nodes)
        ka = el.assemble(el.bar_stiffness(self.h, p.axial_stiffness * ones), 1, self.n_nodes)
        ma = el.assemble(el.bar_mass(self.h, p.axial_mass * ones), 1, self.n_nodes)
        self.axial_stiffness = sp.csr_matrix(ka[amask][:, amask])
        self.axial_mass = sp.csr_matrix(ma[amask][:, amask])
        la = el.assemble_rect(el.bar_mass(self.h, ones), 1, 1, self.n_nodes)  # int N^T N
        self._axial_load = sp.csr_matrix(la[amask, :])

    def _reduce(self, a: sp.csr_matrix) -> sp.csr_matrix:
        return sp.csr_matrix(a[self._free][:, self._free])

    def _curvature_matrix(self) -> sp.csr_matrix:
        """(n_nodes, n_t): nodal u_zz as the mean of the adjacent elements' end curvatures;
        zero at the pinned ends (the natural boundary condition)."""
        _, _, d2a = el.hermite(np.array([0.0]), self.h)
        _, _, d2b = el.hermite(np.array([1.0]), self.h)
        rows, cols, vals = [], [], []
        for e in range(self.n_elements):
            dofs = np.arange(2 * e, 2 * e + 4)
            for node, d2 in ((e, d2a[e, 0]), (e + 1, d2b[e, 0])):
                rows += [node] * 4
                cols += list(dofs)
                vals += list(0.5 * d2)
        c = sp.csr_matrix((vals, (rows, cols)), shape=(self.n_nodes, 2 * self.n_nodes))
        c = sp.lil_matrix(c[:, self._free])
        c[0, :] = 0.0
        c[self.n_nodes - 1, :] = 0.0
        return sp.csr_matrix(c)

    # -- tension and flow ------------------------------------------------------------------
    def effective_tension(self, top_tension: float | None = None,
                          flow_accel: float = 0.0) -> np.ndarray:
        """T_e at the nodes (n_nodes,) [N] for a wall top tension [N] (default: config)."""
        t = self.props.top_tension if top_tension is None else top_tension
        return effective_tension(self.props, self.z, t, flow_accel)

    def wall_tension(self, t_eff: np.ndarray, flow_accel: float = 0.0) -> np.ndarray:
        """T_w at the nodes (n_nodes,) [N] from T_e (n_nodes,) [N]."""
        return wall_tension(self.props, self.z, t_eff, flow_accel)

    def geometric(self, tension: np.ndarray) -> sp.csr_matrix:
        """Geometric stiffness for a nodal tension profile (n_nodes,) [N], linear per element."""
        return self._reduce(el.assemble(el.beam_geometric(self.h, el.at_gauss(tension)), 2,
                                        self.n_nodes))

    def stiffness(self, tension: np.ndarray, flow_speed: float = 0.0) -> sp.csr_matrix:
        """Transverse stiffness K_b + K_g(T_e - m_i U^2) [N/m] for nodal T_e [N], U [m/s]."""
        return sp.csr_matrix(self.bending + self.geometric(
            tension - self.props.contents_mass * flow_speed**2))

    def gyroscopic(self, flow_speed: float) -> sp.csr_matrix:
        """Coriolis matrix int 2 m_i U N^T N' [kg/s] (skew on the free DOFs)."""
        return sp.csr_matrix(2.0 * self.props.contents_mass * flow_speed * self.gyroscopic_unit)

    def critical_flow_speed(self, tension: np.ndarray | None = None) -> float:
        """Divergence speed U_cd [m/s]: the smallest U with K_b + K_g(T_e - m_i U^2) singular,
        from the generalized eigenproblem (K_b + K_g(T_e)) phi = U^2 m_i K_g(1) phi."""
        t = self.effective_tension() if tension is None else np.asarray(tension, float)
        if self.props.contents_mass <= 0.0:
            return math.inf
        a = sp.csr_matrix(self.bending + self.geometric(t))
        b = self.props.contents_mass * self.geometric_unit
        if self.n_t <= DENSE_EIG_LIMIT:
            lam = sla.eigh(a.toarray(), b.toarray(), eigvals_only=True, subset_by_index=[0, 0])[0]
        else:
            lam = spla.eigsh(a.tocsc(), k=1, M=b.tocsc(), sigma=0.0, which="LM",
                             return_eigenvectors=False)[0]
        return math.sqrt(lam) if lam > 0 else 0.0

    # -- axial -----------------------------------------------------------------------------
    def axial_load(self, top_tension: float | None = None) -> np.ndarray:
        """Axial consistent loads (n_a,) [N]: steel weight -m_s g and the wall top tension."""
        t = self.props.top_tension if top_tension is None else top_tension
        f = self._axial_load @ np.full(self.n_nodes, -self.props.structural_mass * self.props.gravity)
        f[-1] += t
        return f

    # -- damping ---------------------------------------------------------------------------
    def rayleigh(self, tension: np.ndarray) -> tuple[float, float]:
        """Rayleigh coefficients (a0 [1/s], a1 [s]) giving the configured damping ratio at the
        first and tenth transverse frequencies, estimated by the uniform-tension formula
        (docs/physics.md §12) with the mean effective tension."""
        zeta = self.config.riser.damping_ratio
        t = max(float(np.mean(tension)), 0.0)
        w1, w2 = (2 * math.pi * uniform_tension_frequency(n, self.props.length, t,
                  self.props.bending_stiffness, self.props.transverse_mass) for n in (1, 10))
        return 2 * zeta * w1 * w2 / (w1 + w2), 2 * zeta / (w1 + w2)

    def axial_rayleigh(self) -> tuple[float, float]:
        """Rayleigh coefficients for the axial bar (fixed bottom, force at the top) at its
        first two frequencies (2n - 1) pi / (2 L) sqrt(EA / m)."""
        zeta = self.config.riser.damping_ratio
        c = math.sqrt(self.props.axial_stiffness / self.props.axial_mass)
        w1, w2 = (math.pi * (2 * n - 1) / (2 * self.props.length) * c for n in (1, 2))
        return 2 * zeta * w1 * w2 / (w1 + w2), 2 * zeta / (w1 + w2)

    # -- statics and modes -----------------------------------------------------------------
    def static_state(self, current=None, top_tension: float | None = None,
                     flow_rate: float | None = None) -> StaticState:
        """Static state (:class:`~riser_ros.model.structure.statics.StaticState`) under a current (a
        :class:`~riser_ros.model.loads.current_field.CurrentField`, integrated exactly over the
        elements, or nodal values (n_nodes, 2) [m/s], linear between the nodes; default: the
        configured one), top tension [N], flow [m^3/s]."""
        c = configured_current(self.config, self.z) if current is None else current
        q = self.config.flow.rate if flow_rate is None else flow_rate
        return solve_static(self, c, top_tension, self.props.flow_speed(q))

    def natural_frequencies(self, n_modes: int = 10, top_tension: float | None = None,
                            flow_rate: float | None = None) -> np.ndarray:
        """The lowest transverse natural frequencies of one plane (n_modes,) [Hz], with the
        Coriolis term when the flow rate [m^3/s] (default: the configured one) is not zero."""
        q = self.config.flow.rate if flow_rate is None else flow_rate
        return compute_modes(self, n_modes, top_tension, self.props.flow_speed(q)).frequencies_hz

def uniform_tension_frequency(n: int, length: float, tension: float, ei: float,
                              mass: float) -> float:
    """f_n [Hz] of a pinned–pinned tensioned beam: (n / 2L) sqrt(T/m) sqrt(1 + n^2 pi^2 EI /
    (T L^2)), written to stay finite at T = 0; L [m], T [N], EI [N m^2], m [kg/m]."""
    k = n * math.pi / length
    return math.sqrt((tension * k**2 + ei * k**4) / mass) / (2 * math.pi)

