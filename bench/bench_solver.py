#!/usr/bin/env python3
"""Solver benchmark: steps per second of the FE core, compiled kernel against the numpy one.

    python bench/bench_solver.py [--repeats 7] [--steps 5000] [--quick]

Prints, for the Delta Flume riser (config/riser.yaml) and the field riser
(config/deepwater_ttr.yaml), both planes, axial and drag at dt = 1 ms, the median steps per
second of the public ``Simulator.step`` with ``solver.kernel: compiled`` and ``numpy`` for
50..800 elements (the two timed in alternation, the ratio the median of the per-repeat ratios);
VIV on at dt = 0.5 ms; a plain reference timed in the same run (one plane, HHT-alpha with a
banded LU factored once, explicit drag: what a careful numpy user writes) and the model's ratio
to it; the split of one compiled step (its pieces timed alone in compiled loops); the cost of a
varying top tension; ``riser sim`` 60 s with VIV and its recording against ``--no-record``
(zstd, lz4 and no chunk compression with the disk they take per simulated minute, the
recording in its own process, live fatigue off); the peak memory; last, the issue's rows as
a table ready to paste (start-up: bench/bench_startup.py). The machine is shared: read the
ratios, timed in the same run, before the absolute figures.
"""

from __future__ import annotations

import argparse
import math
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # run from a checkout
from riser_ros.model import Simulator, load_config  # noqa: E402
from riser_ros.model.solver.banded import BandedLU  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SIZES = (50, 100, 200, 400, 800)


def timed(fn, steps: int) -> float:
    """Seconds per step of fn(steps) [s]."""
    t0 = time.perf_counter()
    fn(steps)
    return (time.perf_counter() - t0) / steps


def interleaved(fns, steps: int, repeats: int) -> list[list[float]]:
    """Per repeat, seconds per step of each fn, the fns timed one after the other."""
    for fn in fns:
        fn(200)   # warm up
    out = [[] for _ in fns]
    for _ in range(repeats):
        for fn, o in zip(fns, out):
            o.append(timed(fn, steps))
    return out


def make(config: str, overrides, kernel: str, start: str = "static") -> Simulator:
    cfg = load_config(ROOT / "config" / config, list(overrides) + [f"solver.kernel={kernel}"])
    return Simulator(cfg, start=start)


def ab(config: str, overrides, steps: int, repeats: int) -> tuple[float, float, float]:
    """(compiled steps/s, numpy steps/s, median ratio) for one configuration."""
    c, n = (make(config, overrides, k) for k in ("compiled", "numpy"))
    tc, tn = interleaved([c.step, n.step], steps, repeats)
    return (1 / statistics.median(tc), 1 / statistics.median(tn),
            statistics.median(b / a for a, b in zip(tc, tn)))


class PlainHHT:
    """Reference: one plane, HHT-alpha (alpha = -0.05) in acceleration form, explicit drag at
    v_n, the effective matrix factored once (banded LU, LAPACK dgbtrs per step)."""

    def __init__(self, sim: Simulator, alpha: float = -0.05) -> None:
        r, dt = sim.riser, sim.dt
        t_e = r.effective_tension()
        m, k = r.mass.tocsr(), r.stiffness(t_e).tocsr()
        a0, a1 = r.rayleigh(t_e)
        c = (a0 * m + a1 * k).tocsr()
        self.alpha, self.dt = alpha, dt
        self.beta, self.gamma = 0.25 * (1 - alpha) ** 2, 0.5 - alpha
        self.m, self.c, self.k = m, c, k
        s = m + (1 + alpha) * self.gamma * dt * c + (1 + alpha) * self.beta * dt**2 * k
        self.lu = BandedLU(s.tocsr())
        self.load = r.load.tocsr()
        self.idx = r.u_index
        self.kd = sim.drag_factor
        self.cur = sim.current[:, 0]
        n = r.n_t
        self.u, self.v, self.a = np.zeros(n), np.zeros(n), np.zeros(n)
        self.vn = np.zeros(r.n_nodes)

    def step(self, steps: int) -> None:
        dt, al, b, g = self.dt, self.alpha, self.beta, self.gamma
        for _ in range(steps):
            self.vn[1:-1] = self.v[self.idx]
            vr = self.cur - self.vn
            f = self.load @ (self.kd * np.abs(vr) * vr)
            u_p = self.u + dt * self.v + dt * dt * (0.5 - b) * self.a
            v_p = self.v + dt * (1 - g) * self.a
            rhs = (f - self.c @ ((1 + al) * v_p - al * self.v)
                   - self.k @ ((1 + al) * u_p - al * self.u))
            a_new = self.lu.solve(rhs)
            self.u = u_p + b * dt * dt * a_new
            self.v = v_p + g * dt * a_new
            self.a = a_new


def split(steps: int, n_el: int = 100) -> dict[str, float]:
    """Time per compiled step [us] on the Delta Flume riser and its pieces, each timed alone in
    a compiled loop over the simulator's own arrays: the drag predictor, v* at the points, the
    Morison drag and its DOF loads (one pass over the points); the rest of the right-hand side
    B [u; v; a]; the banded solve; the update; the remainder (hooks, the call) by difference."""
    from numba import njit

    from riser_ros.model.solver.banded_kernel import band3_matvec_add, cholesky_solve_b3
    from riser_ros.model.solver.compiled_step import point_stencil

    sim = make("riser.yaml", [f"solver.n_elements={n_el}"], "compiled")
    whole = statistics.median(interleaved([sim.step], steps, 5)[0]) * 1e6
    op, n, nt = sim.op, sim.n, sim.riser.n_t
    bands, _, (kind, fac, inv, kl, ku) = op.kernel_terms()
    view = sim.kernel_view()
    cols, vals, w = point_stencil(view.quad.interp, view.quad.weight)
    ng = view.quad.size

    @njit
    def loads(k, buf, a_prev, vs, cols, vals, w, c, kp, ct, fp, y, n, nt, ng):
        for _ in range(k):
            for p in range(2):
                for i in range(nt):
                    vs[p, i] = (buf[p, 2 * n + i] * 0.5 + a_prev[p, i] * 0.5) * 1e-3 + \
                        buf[p, n + i]
            for g in range(ng):
                for p in range(2):
                    v = 0.0
                    for j in range(4):
                        v += vals[g, j] * vs[p, cols[g, j]]
                    r0, r1 = c[0, g] - v, c[1, g] - v
                    f = r0 * math.sqrt(r0 * r0 + r1 * r1) * kp[g] + v * ct[g]
                    fp[p, g] = f
                    for j in range(4):
                        y[p, cols[g, j]] += vals[g, j] * f * w[g]

    @njit
    def rhs(k, bands, buf, y, n, nt):
        for _ in range(k):
            band3_matvec_add(bands, buf[0], y[0], n, n)
            band3_matvec_add(bands, buf[1], y[1], n, nt)

    @njit
    def solve(k, fac, inv, y, n, nt):
        for _ in range(k):
            cholesky_solve_b3(fac, inv, y[0], y[1], n, nt)

    @njit
    def update(k, buf, y, n, nt):
        for _ in range(k):
            for p in range(2):
                m = n if p == 0 else nt
                for i in range(m):
                    an = y[p, i]
                    u, v, a = buf[p, i], buf[p, n + i], buf[p, 2 * n + i]
                    buf[p, i] = u + 1e-3 * v + 1e-7 * a + 1e-7 * an
                    buf[p, n + i] = v + 1e-4 * a + 1e-4 * an
                    buf[p, 2 * n + i] = an

    buf = sim.buf.copy()
    vs = np.zeros((2, nt))
    y = np.ones((2, n)) * 1e-9
    fp = op.point_force.copy()
    pieces = {
        "predictor + drag + point loads": lambda k: loads(
            k, buf, view.a_prev.copy(), vs, cols, vals, w, view.c_pts, view.k_pts, view.ct,
            fp, np.zeros((2, n)), n, nt, ng),
        "B [u; v; a]": lambda k: rhs(k, bands, buf, y, n, nt),
        "banded solve": lambda k: solve(k, fac, inv, y, n, nt),
        "update": lambda k: update(k, np.zeros_like(buf), y, n, nt),
    }
    us = {}
    for name, fn in pieces.items():
        fn(10)
        us[name] = statistics.median(timed(fn, steps) for _ in range(5)) * 1e6
    us["rest (difference)"] = whole - sum(us.values())
    us["whole step"] = whole
    return us


def tension_variation_ratio(steps: int, repeats: int) -> tuple[float, float, float]:
    """Cost of a compiled step with a varying top tension (100 N, 2 s, below the refactor
    threshold) over one without, and with the axial feedback, Delta Flume at 100 elements:
    (ratio, us/step without, ratio with feedback), timed in alternation."""
    tv = ["riser.tension_amplitude=100.0", "riser.tension_period=2.0"]
    sims = [make("riser.yaml", [], "compiled"), make("riser.yaml", tv, "compiled"),
            make("riser.yaml", tv + ["riser.axial_tension_feedback=true"], "compiled")]
    times = interleaved([s.step for s in sims], steps, repeats)
    ratios = [statistics.median(b / a for a, b in zip(times[0], t)) for t in times[1:]]
    return ratios[0], 1e6 * statistics.median(times[0]), ratios[1]


#: The plain rows: no VIV, no top spring, dt = 1 ms (config/riser.yaml has both on since
#: issue 19; the 800-element target of issue 21 was set on the plain riser).
PLAIN = ["viv.enabled=false", "riser.top_spring=0.0", "solver.dt=0.001"]
#: riser sim with VIV (the recording target's case): the Delta Flume riser, dt = 0.5 ms.
VIV = ["viv.enabled=true", "solver.dt=0.0005"]


def sim_recording(duration: float, repeats: int, overrides) -> tuple[float, float, float, int]:
    """``riser sim`` with its recording against ``--no-record`` (Delta Flume riser with
    ``overrides``, ``duration`` [s] simulated), timed in alternation from the run's start to
    the recording closed (complete on disk): (median s recorded, median s not, median ratio
    not/recorded, bytes written)."""
    from riser_ros.model.runs.run import run_simulation
    from riser_ros.recording.sim_recording import SimRecording
    cfg = load_config(ROOT / "config" / "riser.yaml", list(overrides))
    z = Simulator(cfg).riser.z
    rec_s, plain_s = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(repeats):
            t0 = time.perf_counter()
            run_simulation(cfg, duration, live_fatigue=False)
            plain_s.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            rec = SimRecording(cfg, z, name=f"run{k}", directory=tmp)
            try:
                run_simulation(cfg, duration, on_sample=rec.on_sample, on_event=rec.on_event,
                               live_fatigue=False)     # the recording counts it, as riser sim
            finally:
                status = rec.close()
            rec_s.append(time.perf_counter() - t0)
            if status.error or status.dropped:
                raise SystemExit(f"recording failed: {status}")
    return (statistics.median(rec_s), statistics.median(plain_s),
            statistics.median(p / r for p, r in zip(plain_s, rec_s)), status.bytes_written)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--quick", action="store_true", help="100 and 800 elements only")
    args = ap.parse_args()
    st, rp = args.steps, args.repeats
    sizes = (100, 800) if args.quick else SIZES
    print(f"riser_ros solver benchmark: dt = 1 ms, both planes + axial + drag, no VIV, no top "
          f"spring; median "
          f"of {rp} x {st} steps; compiled and numpy kernels timed in alternation")
    rates, numpy_rates = {}, {}
    for config, label in (("riser.yaml", "Delta Flume riser"),
                          ("deepwater_ttr.yaml", "field riser (1500 m)")):
        print(f"\n{label}:")
        print(f"  {'elements':>8}  {'compiled/s':>10}  {'us/step':>7}  {'numpy/s':>8}  "
              f"{'compiled/numpy':>14}")
        for n_el in sizes:
            c, n, ratio = ab(config, [*PLAIN, f"solver.n_elements={n_el}"],
                             max(st // max(n_el // 100, 1), 500), rp)
            rates[(config, n_el)] = c
            numpy_rates[(config, n_el)] = n
            print(f"  {n_el:>8}  {c:10.0f}  {1e6 / c:7.1f}  {n:8.0f}  {ratio:14.2f}")
        print(f"  cost of a step at 800 elements / at 100: "
              f"{rates[(config, 100)] / rates[(config, 800)]:.2f}")
    c, n, ratio = ab("riser.yaml", ["viv.enabled=true", "solver.dt=0.0005"], st, rp)
    print(f"\nVIV on, Delta Flume, 100 elements, dt = 0.5 ms: compiled {c:.0f} steps/s, numpy "
          f"{n:.0f} steps/s, compiled/numpy {ratio:.2f}")

    sim = make("riser.yaml", [], "compiled")
    ref = PlainHHT(sim)
    tc, tr = interleaved([sim.step, ref.step], st, rp)
    ratio = statistics.median(b / a for a, b in zip(tc, tr))
    print(f"\nplain reference (one plane, HHT, banded LU factored once, explicit drag, 100 "
          f"elements): {1 / statistics.median(tr):.0f} steps/s")
    print(f"riser_ros compiled (two planes + axial + drag): {1 / statistics.median(tc):.0f} "
          f"steps/s = {ratio:.2f} x the reference (median of per-repeat ratios)")

    for n_el in (100, 800):
        print(f"\nsplit of one compiled step (Delta Flume, {n_el} elements) [us]:")
        for name, us in split(max(st * 100 // n_el, 500), n_el).items():
            print(f"  {name:>30}: {us:6.2f}")
    recording = {}
    print("\nriser sim, 60 s simulated with VIV (dt = 0.5 ms), recording (live fatigue on, "
          "until closed) vs --no-record, interleaved:")
    for label, over in (("zstd, writer thread (the defaults)", []),
                        ("lz4, writer thread", ["recording.compression=lz4"]),
                        ("none, writer thread", ["recording.compression=none"]),
                        ("zstd, writer process", ["recording.writer=process"]),
                        ("zstd, live fatigue off", ["fatigue.enabled=false"])):
        rec, plain, ratio, size = sim_recording(60.0, rp, VIV + over)
        recording[label] = ratio
        print(f"  {label:36s} {rec:6.3f} s vs {plain:6.3f} s: {ratio:.2f} x the speed; "
              f"{size / 1e6:.1f} MB per simulated minute")
    ratio, plain_us, feedback = tension_variation_ratio(st, max(rp, 9))
    print(f"\nvarying top tension (100 N at 2 s, no refactor), compiled: {ratio:.3f} x the "
          f"cost of a step without ({plain_us:.1f} us); with the axial feedback {feedback:.3f} x")
    print("\n(start-up times: bench/bench_startup.py)")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"\npeak memory (max RSS of this process): {peak:.1f} MiB")
    print("\n| figure | reference, same run | measured | target |")
    print("| --- | --- | --- | --- |")
    print(f"| riser sim 60 s with VIV, recording until closed, vs --no-record | --no-record | "
          f"{recording['zstd, writer thread (the defaults)']:.2f} x (live fatigue off: "
          f"{recording['zstd, live fatigue off']:.2f} x) | >= 0.9 x |")
    for config, label in (("riser.yaml", "Delta Flume"), ("deepwater_ttr.yaml", "field riser")):
        c800 = rates[(config, 800)]
        print(f"| 800 elements, dt 1 ms, steps/s ({label}) | numpy kernel "
              f"{numpy_rates[(config, 800)]:,.0f} | {c800:,.0f} | >= 20,000 |")


if __name__ == "__main__":
    main()
