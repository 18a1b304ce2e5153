#!/usr/bin/env python3
"""Peer comparison: OpenSees (openseespy) time history of the same riser, factored once.

    pip install openseespy        # benchmark-only peer, not a dependency of riser_ros
    python bench/bench_peers.py [--steps 5000] [--repeats 5] [--sizes 100 800]

Builds the Delta Flume riser (config/riser.yaml, every number read from riser_ros's
``load_config`` / ``Riser``) in OpenSees as a LINEAR model of ONE transverse plane: 2-D
elasticBeamColumn elements (EA, EI, consistent mass ``-cMass`` of riser_ros's transverse mass
m_s + m_i + m_a), a PDelta transformation carrying riser_ros's effective tension (preloaded by
nodal axial loads, so the element axial forces are the element means of T_e), pinned-pinned,
Rayleigh damping with ``riser.rayleigh(t_e)``, and the drag of the configured current on the
riser at rest as a fixed nodal load pattern (riser_ros's consistent loads). OpenSees has no
Morison drag: there is no drag feedback. Analysis: constraints Plain, numberer RCM, system
BandSPD, algorithm Linear -factorOnce, integrator GeneralizedAlpha with riser_ros's rho_inf,
analysis Transient, dt = 1 ms. It is verified before it is timed: the first natural frequency
(``eigen``) against ``Riser.natural_frequencies`` and the static deflection against
``Riser.static_state`` (the same linear load), with their relative differences.

Then, interleaved in the same run (median of the repeats, ratios the median of per-repeat
ratios): ``ops.analyze(N, dt)``, riser_ros's compiled ``Simulator.step`` (both planes + axial
+ drag feedback) and the numpy one-plane reference ``PlainHHT`` of bench/bench_solver.py.

What it compares: the cost per step of a linear plane of the same mesh, each code used as its
users would (OpenSees through its Python interpreter, one ``analyze`` call for N steps). What it
does not: OpenSees here solves ONE linear plane without drag, riser_ros two planes, the axial
bar and the Morison drag; OpenSees's PDelta transformation carries only the chord (string)
part of the geometric stiffness (N/L on the chord rotation, converged at 100 elements, see the
checks); riser_ros's damping also holds the linearised drag, OpenSees's only Rayleigh's. Both
start at the static state (riser_ros's default start); the script prints how far OpenSees
drifts from it over the timed steps (a check of its integrator: GeneralizedAlpha is given
alphaM, alphaF only, see ``build``). No peer was tuned. Report, do not tune.

Measured (openseespy 3.7.1.2 + openseespylinux 3.7.1.2 from PyPI, OpenSees 3.7.1; 2-core
shared machine, so indicative; defaults: 5 repeats, 5000 steps at 100 elements, 625 at 800):
  checks, 100 el.: f1 OpenSees 0.73715 Hz, riser_ros 0.73718 Hz (-0.004 %); max static
  deflection 49.168 mm against 49.161 mm (+0.014 %); 800 el.: -0.0001 % and +0.0002 %
                                 100 elements              800 elements
                           steps/s  us/step  x rr     steps/s  us/step  x rr
  OpenSees (1 plane, lin.)    4545    220.0  0.030        555   1802.3  0.032
  riser_ros compiled        148588      6.7  1.000      17146     58.3  1.000
  PlainHHT numpy (1 plane)   34702     28.8  0.237      11668     85.7  0.681
(x rr: steps/s over riser_ros's, the median of per-repeat ratios.) The whole run takes ~15 s.
Install note: openseespylinux's bundled liblapack.so.3 needs libblas.so.3, which it ships in
its lib/ but cannot find (no RUNPATH; zhuminjie/OpenSeesPyDoc#319); this script preloads the
bundled copy, and says so if the import still fails.
"""

from __future__ import annotations

import argparse
import ctypes
import importlib.util
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))                     # run from a checkout
sys.path.insert(0, str(ROOT / "bench"))
from bench_solver import PlainHHT, interleaved  # noqa: E402

from riser_ros.model import Simulator, load_config
from riser_ros.model.loads import hydrodynamics as hyd
from riser_ros.model.loads.current_field import CurrentQuadrature  # noqa: E402
from riser_ros.model.solver.integrator import AlphaParameters  # noqa: E402


def import_opensees():
    """(the openseespy.opensees module, "") or (None, the reason it cannot be used)."""
    if importlib.util.find_spec("openseespy") is None:
        return None, "openseespy is not installed (pip install openseespy)"
    spec = importlib.util.find_spec("openseespylinux")
    if spec is not None and spec.origin:          # preload its own libblas (see the docstring)
        blas = Path(spec.origin).parent / "lib" / "libblas.so.3"
        if blas.exists():
            try:
                ctypes.CDLL(str(blas), mode=ctypes.RTLD_GLOBAL)
            except OSError as err:
                return None, f"cannot load openseespylinux's {blas}: {err}"
    try:
        import openseespy.opensees as ops
    except Exception as err:                      # noqa: BLE001 - report any failure, exit 0
        why, cause = [f"{type(err).__name__}: {err}"], err.__context__ or err.__cause__
        while cause is not None:
            why.append(f"{type(cause).__name__}: {cause}")
            cause = cause.__context__ or cause.__cause__
        return None, "import openseespy.opensees failed: " + " <- ".join(why)
    return ops, ""


def drag_load(sim: Simulator) -> np.ndarray:
    """Consistent x-plane DOF loads (n_t,) [N, N m] of the configured current on the riser at
    rest, k |c| c integrated over the elements as riser_ros's static solution does."""
    r = sim.riser
    field = hyd.configured_current(sim.config, r.z)
    quad = CurrentQuadrature(r.z, field.breaks)
    return (quad.load @ hyd.drag_force(sim.drag_factor, field.values(quad.z)))[:, 0]


def build(ops, sim: Simulator) -> dict:
    """The OpenSees model of one plane of sim's riser, preloaded with T_e, statically deflected
    by the drag, and set up for the transient; returns its check figures (floats) and the
    static deflection "u_ops" (n_nodes,) [m]."""
    r, p = sim.riser, sim.riser.props
    n = r.n_elements
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)      # x transverse, y along the riser, rotation
    for i, z in enumerate(r.z):
        ops.node(i + 1, 0.0, float(z))
    ops.fix(1, 1, 1, 0)
    ops.fix(n + 1, 1, 0, 0)
    ops.geomTransf("PDelta", 1)
    for e in range(n):                            # E = 1: A carries EA, Iz carries EI
        ops.element("elasticBeamColumn", e + 1, e + 1, e + 2, p.axial_stiffness, 1.0,
                    p.bending_stiffness, 1, "-mass", p.transverse_mass, "-cMass")
    t_e = r.effective_tension()
    t_el = 0.5 * (t_e[:-1] + t_e[1:])             # element axial forces [N]
    ops.timeSeries("Constant", 1)
    ops.pattern("Plain", 1, 1)
    for i in range(1, n):
        ops.load(i + 1, 0.0, float(t_el[i - 1] - t_el[i]), 0.0)
    ops.load(n + 1, 0.0, float(t_el[-1]), 0.0)

    def static() -> None:
        ops.wipeAnalysis()
        for cmd in (("constraints", "Plain"), ("numberer", "RCM"), ("system", "BandSPD"),
                    ("algorithm", "Linear"), ("integrator", "LoadControl", 1.0),
                    ("analysis", "Static")):
            getattr(ops, cmd[0])(*cmd[1:])
        if ops.analyze(1) != 0:
            raise RuntimeError("OpenSees static analysis failed")
        ops.loadConst("-time", 0.0)

    static()                                      # the tension preload
    axial = np.array([ops.eleResponse(e + 1, "localForce")[3] for e in range(n)])
    f1_ops = ops.eigen(1)[0] ** 0.5 / (2 * np.pi)  # genBandArpack, after the preload
    f1_rr = float(r.natural_frequencies(1)[0])
    load = drag_load(sim)                         # free DOF j = full DOF j + 1 (j < n_t - 1)
    full = np.concatenate([[0.0], load[:-1], [0.0], load[-1:]])  # (u_i, u_z,i) per node
    ops.pattern("Plain", 2, 1)
    for i in range(n + 1):                        # OpenSees rotation = -du/dz here
        ops.load(i + 1, float(full[2 * i]), 0.0, float(-full[2 * i + 1]))
    static()                                      # the drag: deflected, then held constant
    u_ops = np.array([ops.nodeDisp(i + 1, 1) for i in range(n + 1)])
    u_rr = r.static_state().displacement[:, 0]
    a0, a1 = r.rayleigh(t_e)
    gen = AlphaParameters.from_rho(sim.config.solver.rho_inf)
    ops.wipeAnalysis()
    ops.rayleigh(a0, a1, 0.0, 0.0)
    ops.constraints("Plain")
    ops.numberer("RCM")
    ops.system("BandSPD")
    ops.algorithm("Linear", "-factorOnce")
    a_m, a_f = 1 - gen.alpha_m, 1 - gen.alpha_f   # OpenSees weights the new state by alpha
    # two arguments: OpenSees's defaults gamma = 1/2 + a_m - a_f, beta = (1 + a_m - a_f)^2 / 4
    # are riser_ros's; the four-argument form reads them as <beta gamma>, not as its usage
    # line's <gamma beta> (passing gamma, beta makes this model blow up within a second)
    assert abs(0.5 + a_m - a_f - gen.gamma) < 1e-12 and \
        abs(0.25 * (1 + a_m - a_f) ** 2 - gen.beta) < 1e-12
    ops.integrator("GeneralizedAlpha", a_m, a_f)
    ops.analysis("Transient")
    return {"f1_ops": f1_ops, "f1_rr": f1_rr, "umax_ops": float(np.max(np.abs(u_ops))),
            "umax_rr": float(np.max(np.abs(u_rr))),
            "shape": float(np.linalg.norm(u_ops - u_rr) / np.linalg.norm(u_rr)),
            "axial": float(np.max(np.abs(axial - t_el)) / np.max(t_el)), "u_ops": u_ops}


def compare(ops, n_el: int, steps: int, repeats: int) -> None:
    """Verify, then time the three step loops at n_el elements and print the table."""
    cfg = load_config(ROOT / "config" / "riser.yaml",
                      [f"solver.n_elements={n_el}", "solver.dt=0.001"])
    sim = Simulator(cfg)
    dt = sim.dt
    t0 = time.perf_counter()
    chk = build(ops, sim)
    print(f"\n{n_el} elements, {steps} steps a repeat (OpenSees model built and checked in "
          f"{time.perf_counter() - t0:.1f} s):")
    print(f"  preload: element axial force vs riser_ros's T_e, max rel. diff "
          f"{chk['axial']:.1e}")
    print(f"  first natural frequency: OpenSees {chk['f1_ops']:.5f} Hz, riser_ros "
          f"{chk['f1_rr']:.5f} Hz, rel. diff {chk['f1_ops'] / chk['f1_rr'] - 1:+.4%}")
    print(f"  static deflection under the drag of the current at rest: max |u| OpenSees "
          f"{chk['umax_ops'] * 1e3:.4f} mm, riser_ros {chk['umax_rr'] * 1e3:.4f} mm, rel. diff "
          f"{chk['umax_ops'] / chk['umax_rr'] - 1:+.4%}; shape ||du|| / ||u|| "
          f"{chk['shape']:.4%}")

    def opensees(k: int) -> None:
        if ops.analyze(k, dt) != 0:
            raise RuntimeError("OpenSees transient analysis failed")

    ref = PlainHHT(sim)
    names = ("OpenSees (1 linear plane, no drag)", f"riser_ros {sim.kernel} (2 planes+axial+drag)",
             "PlainHHT numpy (1 plane, explicit drag)")
    times = interleaved([opensees, sim.step, ref.step], steps, repeats)
    drift = np.max(np.abs(np.array([ops.nodeDisp(i + 1, 1) for i in range(n_el + 1)])
                          - chk["u_ops"])) / chk["umax_ops"]
    print(f"  after {ops.getTime():.1f} s of OpenSees time history (started at the static "
          f"state, load held): max drift from it {drift:.1e} of max |u|")
    print(f"  {'':42} {'steps/s':>9} {'us/step':>8} {'x riser_ros':>11}")
    for name, t in zip(names, times):
        ratio = statistics.median(a / b for a, b in zip(times[1], t))
        print(f"  {name:42} {1 / statistics.median(t):9.0f} "
              f"{1e6 * statistics.median(t):8.1f} {ratio:11.3f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=5000, help="steps per repeat at 100 elements")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--sizes", type=int, nargs="+", default=[100, 800])
    args = ap.parse_args()
    ops, why = import_opensees()
    if ops is None:
        print(f"bench_peers: OpenSees not available, nothing compared: {why}")
        return
    print(f"OpenSees {ops.version()} (openseespy) against riser_ros, Delta Flume riser, dt = 1 "
          f"ms; median of {args.repeats} repeats, the three loops interleaved. OpenSees solves "
          f"one LINEAR plane with no drag (it has no Morison drag): the comparison is per step "
          f"of a linear plane. Report, do not tune.")
    for n_el in args.sizes:
        compare(ops, n_el, max(args.steps * 100 // max(n_el, 100), 500), args.repeats)
    ops.wipe()


if __name__ == "__main__":
    main()
