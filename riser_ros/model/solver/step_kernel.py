"""The compiled step: many steps of :meth:`Simulator.step` in one Numba kernel call.

:func:`run_steps` does, per step and in the order of :mod:`~riser_ros.model.loads.load_hook`,
what the numpy step does: the drag predictor v* at the transverse DOFs, v* at the current's
Gauss points, the Morison drag k_g |c - v*| (c - v*) + C_t v* (+ the inertia of an accelerating
current), the built-in hooks' loads (tension variation, VIV lift at q*, the moving top's
coupling load and top-node drag), the right-hand side B [u; v; a] + P f + P_p f_p + F_const +
the DOF loads, the banded solve (:mod:`.banded_kernel`), the Newmark update, then the hooks'
updates (the wake oscillators' trapezoidal step, the running moments, Vandiver's amplification).
It returns early with status 1 when the tension variation asks for a refactor (the caller
refactors in Python and calls again).

No Python objects inside: every term is an array or a number prepared by
:mod:`.compiled_step`; the packed parameter vectors are described there. Arrays are
plane-major as in the simulator: (2, .) rows x and y.

Over 400 lines, as one module on purpose: it is the compiled form of the numpy step
(simulator.py) and of the built-in hooks' before/after pieces (loads/, viv/), function by
function, and is read beside them; only the banded algebra stands apart (banded_kernel.py).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..viv.synchronisation import ACROSS as _AC
from ..viv.synchronisation import EXCITATION as _EX
from ..viv.synchronisation import INLINE_PHASE as _IP
from ..viv.synchronisation import MOMENTS as _MO
from ..viv.synchronisation import MS as _MS
from ..viv.synchronisation import ON as _ON
from ..viv.synchronisation import PHASE as _PH
from ..viv.synchronisation import RATE as _RA
from ..viv.synchronisation import SIGMA as _SG
from ..viv.synchronisation import TURN as _TU
from ..viv.synchronisation_coupling import AMPLIFICATION as _AM
from ..viv.synchronisation_coupling import CURRENT as _CU
from ..viv.synchronisation_coupling import LINE as _LI
from ..viv.synchronisation_coupling import START_U as _SU
from ..viv.synchronisation_coupling import START_V as _SV
from . import kernel_cache  # noqa: F401 - the kernels' cache: place and stamp (before @njit)
from .banded_kernel import (band3_matvec_add, cholesky_solve2, cholesky_solve_b3, csr_matvec_add,
                            csr_matvec_add2, lu_solve)


@njit(cache=True)
def _tension_before(t, tp, buf, n, nt, dof, kg, fb, x, yk):
    """The tension variation's loads at t_{n+1-af} [s] into dof (2, n) [N]; returns d [N]
    (with a top spring, its share k_s dL at the predicted state; yk (n_t,) is scratch)."""
    mean, amp, omega, built, tau = tp[0], tp[1], tp[2], tp[3], tp[4]
    c0, c1, c2, feedback = tp[6], tp[7], tp[8], tp[9]
    d = mean + amp * math.sin(omega * (t + tau)) - built
    kg_ip, kg_ix, kg_d = kg
    if tp[10] != 0.0:   # the spring: dL = 1/2 sum_p u*_p K_g(1) u*_p (kg holds -K_g(1))
        h2 = 0.5 * tau * tau
        dl = 0.0
        for p in range(2):
            for i in range(nt):
                x[p, i] = buf[p, i] + tau * buf[p, n + i] + h2 * buf[p, 2 * n + i]
                yk[i] = 0.0
            csr_matvec_add(kg_ip, kg_ix, kg_d, x[p], yk, nt)
            for i in range(nt):
                dl -= 0.5 * x[p, i] * yk[i]
        if feedback != 0.0:
            dl -= buf[0, n - 1] + tau * buf[0, 2 * n - 1] + h2 * buf[0, 3 * n - 1] - tp[11]
        d += tp[10] * dl
    dof[0, n - 1] += d
    if feedback == 0.0:
        a0, a1, a2 = d * c0, d * c1, d * c2
        for p in range(2):
            for i in range(nt):
                x[p, i] = a0 * buf[p, i] + a1 * buf[p, n + i] + a2 * buf[p, 2 * n + i]
            csr_matvec_add(kg_ip, kg_ix, kg_d, x[p], dof[p], nt)
        return d
    (st_ip, st_ix, st_d, t_ref, sl_ip, sl_ix, sl_d, slt_ip, slt_ix, slt_d, wh, wa, te,
     sg) = fb
    na = n - nt
    for i in range(na):
        j = nt + i
        wa[i] = buf[0, j] + tau * buf[0, n + j] + 0.5 * tau * tau * buf[0, 2 * n + j]
    te[:] = 0.0
    csr_matvec_add(st_ip, st_ix, st_d, wa, te, te.shape[0])
    for i in range(te.shape[0]):
        te[i] -= t_ref[i]
    ng = sg.shape[1] // te.shape[0]
    for p in range(2):
        for i in range(nt):
            x[p, i] = c0 * buf[p, i] + c1 * buf[p, n + i] + c2 * buf[p, 2 * n + i]
        sg[p, :] = 0.0
        csr_matvec_add(sl_ip, sl_ix, sl_d, x[p], sg[p], sg.shape[1])
        for g in range(sg.shape[1]):
            sg[p, g] *= wh[g] * te[g // ng]
        x[p, :] = 0.0
        csr_matvec_add(slt_ip, slt_ix, slt_d, sg[p], x[p], nt)
        for i in range(nt):
            dof[p, i] -= x[p, i]
    return d


@njit(cache=True)
def _top_before(t, pp, vec, mats, f_last, dof):
    """The moving top's coupling load into dof (2, n) [N] and its node's drag change into
    f_last (2,) [N/m] at t_{n+1-af} [s] (see top_motion.py)."""
    t = t + pp[4]
    t0, tau_r, w, harmonic, kd, col = pp[0], pp[1], pp[2], pp[3], pp[5], int(pp[6])
    x0, v0, a0, x1, amp, c_top = vec[0], vec[1], vec[2], vec[3], vec[4], vec[5]
    cmat, held, lsin, lcos = mats
    vx = 0.0
    vy = 0.0
    if tau_r > 0.0 and t < t0 + tau_r:
        s = max(t - t0, 0.0) / tau_r
        h0 = 1 - 10 * s**3 + 15 * s**4 - 6 * s**5
        h1 = s - 6 * s**3 + 8 * s**4 - 3 * s**5
        h2 = 0.5 * (s**2 - 3 * s**3 + 3 * s**4 - s**5)
        h3 = 10 * s**3 - 15 * s**4 + 6 * s**5
        e0 = -30 * s**2 + 60 * s**3 - 30 * s**4
        e1 = 1 - 18 * s**2 + 32 * s**3 - 15 * s**4
        e2 = 0.5 * (2 * s - 9 * s**2 + 12 * s**3 - 5 * s**4)
        e3 = 30 * s**2 - 60 * s**3 + 30 * s**4
        g0 = -60 * s + 180 * s**2 - 120 * s**3
        g1 = -36 * s + 96 * s**2 - 60 * s**3
        g2 = 0.5 * (2 - 18 * s + 36 * s**2 - 20 * s**3)
        g3 = 60 * s - 180 * s**2 + 120 * s**3
        avx = np.empty((3, 2))
        for p in range(2):
            m1 = v0[p] * tau_r
            m2 = a0[p] * tau_r**2
            avx[2, p] = 0.0 + h0 * x0[p] + h1 * m1 + h2 * m2 + h3 * x1[p]
            avx[1, p] = (0.0 + e0 * x0[p] + e1 * m1 + e2 * m2 + e3 * x1[p]) / tau_r
            avx[0, p] = (0.0 + g0 * x0[p] + g1 * m1 + g2 * m2 + g3 * x1[p]) / tau_r**2
        if harmonic != 0.0:
            sn, cs = math.sin(w * t), math.cos(w * t)
            for p in range(2):
                avx[0, p] -= (w * w * sn) * amp[p]
                avx[1, p] += (w * cs) * amp[p]
                avx[2, p] += sn * amp[p]
        for p in range(2):
            for k in range(3):
                dof[p, col + k] -= (avx[0, p] * cmat[0, k] + avx[1, p] * cmat[1, k]
                                    + avx[2, p] * cmat[2, k])
        vx, vy = avx[1, 0], avx[1, 1]
    else:
        for p in range(2):
            for k in range(3):
                dof[p, col + k] -= held[p, k]
        if harmonic != 0.0:
            sn, cs = math.sin(w * t), math.cos(w * t)
            for p in range(2):
                for k in range(3):
                    dof[p, col + k] -= sn * lsin[p, k] + cs * lcos[p, k]
            vx, vy = w * cs * amp[0], w * cs * amp[1]
    if kd != 0.0:
        cx, cy = c_top[0], c_top[1]
        rx, ry = cx - vx, cy - vy
        sr, sc = kd * math.hypot(rx, ry), kd * math.hypot(cx, cy)
        f_last[0] += sr * rx - sc * cx
        f_last[1] += sr * ry - sc * cy


@njit(cache=True)
def _viv_after(buf, n, osc, ep, y_old, e, eswap, m1, m2, vs, vp, amp, scale, hat, k_pts):
    """The wake oscillators' step and, every stride steps, a sample of the running moments
    (see viv/wake_coupling.py); vs = [weight, count, amp_count] is updated in place."""
    q, r, tau_q, half, heo, pp, ss, dto2 = osc
    ni = ep.shape[1]
    nn = ni + 2
    for i in range(ni):
        j = 2 * i + 1
        y_new = buf[0, n + j] * ep[0, i] + buf[1, n + j] * ep[1, i]
        dy = y_new - y_old[i]
        y_old[i] = y_new
        k = i + 1
        qm = r[k] * half[k] + q[k]
        c = qm * qm * heo[k]
        num = (pp[k] - c) * r[k] - q[k] * dto2[k] + dy
        r[k] = num / (c + ss[k])
        q[k] = qm + r[k] * half[k]
    for k in (0, nn - 1):   # the pinned ends: forcing 0
        qm = r[k] * half[k] + q[k]
        c = qm * qm * heo[k]
        num = (pp[k] - c) * r[k] - q[k] * dto2[k] + 0.0
        r[k] = num / (c + ss[k])
        q[k] = qm + r[k] * half[k]
    stride, alpha, drag_amp, every, diameter, kd = vp[0], vp[1], vp[2], vp[3], vp[4], vp[5]
    count = vs[1] + 1.0
    if count < stride:
        vs[1] = count
        return False
    vs[1] = 0.0
    a = alpha
    vs[0] = vs[0] * (1.0 - a) + a
    for i in range(ni):
        j = 2 * i + 1
        ux, uy = buf[0, j], buf[1, j]
        ex = e[0, i + 1]
        inl = ux * ex + uy * eswap[0, i]
        crs = uy * ex + ux * eswap[1, i]
        d0, d1 = (inl - m1[0, i]) * a, (crs - m1[1, i]) * a
        m1[0, i] += d0
        m1[1, i] += d1
        m2[0, i] += (inl * inl - m2[0, i]) * a
        m2[1, i] += (crs * crs - m2[1, i]) * a
    if drag_amp == 0.0:
        return False
    vs[2] += 1.0
    if vs[2] < every:
        return False
    vs[2] = 0.0
    weight = vs[0]
    if weight <= 0:
        return False
    for i in range(ni):
        mean = m1[1, i] / weight
        var = max(m2[1, i] / weight - mean * mean, 0.0)
        amp[i] = 1.0 + 1.043 * (2.0 * max(math.sqrt(var) / diameter, 0.0)) ** 0.65
        scale[i] = amp[i]
    h_ip, h_ix, h_d = hat
    s = np.ones(nn)
    s[1:-1] = scale
    for g in range(k_pts.shape[0]):
        acc = 0.0
        for jj in range(h_ip[g], h_ip[g + 1]):
            acc += h_d[jj] * s[h_ix[jj]]
        k_pts[g] = kd * acc
    return True


#: synchronisation.TINY and the Taylor series' factors C12 .. C42
_TINY = 1e-300
_C12, _C30, _C6, _C20, _C42 = 1.0 / 12.0, 1.0 / 30.0, 1.0 / 6.0, 1.0 / 20.0, 1.0 / 42.0


@njit(cache=True)
def _rotation(theta):
    """(cos, sin) of theta [rad] by the Taylor series of synchronisation.rotation."""
    t2 = theta * theta
    return (1.0 - 0.5 * t2 * (1.0 - t2 * _C12 * (1.0 - t2 * _C30)),
            theta * (1.0 - t2 * _C6 * (1.0 - t2 * _C20 * (1.0 - t2 * _C42))))


@njit(cache=True)
def _phase_lag(c, s, rc, rs, vel, acc, ms_v, ms_a):
    """sin(phi_m - phi_mid) of synchronisation.SynchronisationBank._phase_lag."""
    cm, sm = c * rc - s * rs, s * rc + c * rs
    return ((-acc * math.sqrt(ms_v) * cm - vel * math.sqrt(ms_a) * sm)
            / (math.sqrt(vel * vel * ms_a + acc * acc * ms_v) + _TINY))


@njit(cache=True)
def _turn(st, row, trow, i, w, half, tau):
    """Rotate the phase in rows row, row + 1 of st by w dt (the half step's rotation
    squared), keep the half step's and the load time's rotations in rows trow .. trow + 3."""
    ch, sh = _rotation(w * half)
    rc, rs = ch * ch - sh * sh, 2.0 * ch * sh
    c, s = st[row, i], st[row + 1, i]
    c1, s1 = c * rc - s * rs, s * rc + c * rs
    fix = 1.5 - 0.5 * (c1 * c1 + s1 * s1)
    st[row, i], st[row + 1, i] = c1 * fix, s1 * fix
    st[trow, i], st[trow + 1, i] = ch, sh
    st[trow + 2, i], st[trow + 3, i] = _rotation(w * tau)


@njit(cache=True)
def _sync_before(buf, n, fo, vstar, st, cp, spar, svp):
    """The synchronisation model's load at t_{n+1-af} at the interior nodes into the nodal
    loads of buf, and the motion at t_n kept in the coupling's rows cp (st: the bank's
    state; viv/synchronisation.py, synchronisation_coupling.py)."""
    kv, cvx, chh = spar[0], spar[4], spar[6]
    mode, kd = svp[0], svp[1]
    for i in range(st.shape[1]):
        j = 2 * i + 1
        cp[_SU, i], cp[_SU + 1, i] = buf[0, j], buf[1, j]
        cp[_SV, i], cp[_SV + 1, i] = buf[0, n + j], buf[1, n + j]
        if st[_ON, i] == 0.0:
            continue
        r0, r1 = cp[_CU, i] - vstar[0, j], cp[_CU + 1, i] - vstar[1, j]
        un = math.sqrt(r0 * r0 + r1 * r1)
        rc, rs = st[_TU + 2, i], st[_TU + 3, i]
        c = st[_PH, i] * rc - st[_PH + 1, i] * rs
        s = st[_PH + 1, i] * rc + st[_PH, i] * rs
        rc, rs = st[_TU + 6, i], st[_TU + 7, i]
        cx = st[_IP, i] * rc - st[_IP + 1, i] * rs
        sx = st[_IP + 1, i] * rc + st[_IP, i] * rs
        u = un * kv
        g_cf = u * (st[_EX, i] * c + chh * (c * cx - s * sx))
        g_il = u * cvx * cx
        f0 = g_il * r0 - g_cf * r1
        f1 = g_il * r1 + g_cf * r0
        if mode != 0.0:
            g = kd * cp[_AM, i] * un
            if mode == 1.0:
                l0, l1 = cp[_LI, i], cp[_LI + 1, i]
                g *= r0 * l0 + r1 * l1
                f0 += g * l0
                f1 += g * l1
            else:
                f0 += g * r0
                f1 += g * r1
        buf[0, fo + i + 1] += f0
        buf[1, fo + i + 1] += f1


@njit(cache=True)
def _sync_after(buf, n, st, cp, spar, svp, tad, tcv):
    """The synchronisation model's step with the step means of the nodal motion and, with the
    amplitude tracked, sigma, sigma*, C_v(A/D) and the drag amplification
    (viv/synchronisation.py, synchronisation_coupling.py)."""
    k, f0, df, alpha, h = spar[1], spar[2], spar[3], spar[5], spar[7]
    tau, dt, inline, g = spar[8], spar[9], spar[10], spar[11]
    a1, a2 = (1.0 - h) * g, 2.0 * h * g          # m_n+1 = a1 m_n + a2 x
    inv_dt = 1.0 / dt
    half = 0.5 * dt
    for i in range(st.shape[1]):
        if st[_ON, i] == 0.0:
            continue
        j = 2 * i + 1
        vm0, vm1 = (buf[0, j] - cp[_SU, i]) * inv_dt, (buf[1, j] - cp[_SU + 1, i]) * inv_dt
        am0 = (buf[0, n + j] - cp[_SV, i]) * inv_dt
        am1 = (buf[1, n + j] - cp[_SV + 1, i]) * inv_dt
        r0, r1 = cp[_CU, i] - vm0, cp[_CU + 1, i] - vm1
        un2 = r0 * r0 + r1 * r1
        un = math.sqrt(un2)
        iu2 = 1.0 / (un2 + _TINY)
        yd, ydd = vm1 * r0 - vm0 * r1, am1 * r0 - am0 * r1
        o0, o1 = st[_MS, i], st[_MS + 1, i]
        n0, n1 = a1 * o0 + a2 * (yd * yd * iu2), a1 * o1 + a2 * (ydd * ydd * iu2)
        st[_MS, i], st[_MS + 1, i] = n0, n1
        lag = _phase_lag(st[_PH, i], st[_PH + 1, i], st[_TU, i], st[_TU + 1, i], yd, ydd,
                         o0 + n0, o1 + n1)
        omega = k * un * (f0 + df * lag)
        omega_x = 2.0 * omega
        if inline != 0.0:
            xd, xdd = vm0 * r0 + vm1 * r1, am0 * r0 + am1 * r1
            o2, o3 = st[_MS + 2, i], st[_MS + 3, i]
            n2, n3 = a1 * o2 + a2 * (xd * xd * iu2), a1 * o3 + a2 * (xdd * xdd * iu2)
            st[_MS + 2, i], st[_MS + 3, i] = n2, n3
            lag = _phase_lag(st[_IP, i], st[_IP + 1, i], st[_TU + 4, i], st[_TU + 5, i], xd,
                             xdd, o2 + n2, o3 + n3)
            omega_x = 2.0 * omega * (1.0 + alpha * lag)
        _turn(st, _PH, _TU, i, omega, half, tau)
        if inline != 0.0:
            _turn(st, _IP, _TU + 4, i, omega_x, half, tau)
        st[_RA, i], st[_RA + 1, i] = omega, omega_x
        d0, d1 = buf[0, j] - half * vm0, buf[1, j] - half * vm1
        y = d0 * st[_AC, i] + d1 * st[_AC + 1, i]
        x = d0 * st[_AC + 1, i] - d1 * st[_AC, i]
        st[_MO, i] = a1 * st[_MO, i] + a2
        st[_MO + 1, i] = a1 * st[_MO + 1, i] + a2 * x
        st[_MO + 2, i] = a1 * st[_MO + 2, i] + a2 * (x * x)
        st[_MO + 3, i] = a1 * st[_MO + 3, i] + a2 * y
        st[_MO + 4, i] = a1 * st[_MO + 4, i] + a2 * (y * y)
    if spar[12] == 0.0:
        return
    # the amplitude tracked: sigma, sigma* at the next load time, C_v(A/D), the amplification
    mode, diameter, frac = svp[0], svp[2], spar[13]
    nt = tad.shape[0]
    for i in range(st.shape[1]):
        if st[_ON, i] == 0.0:
            cp[_AM, i] = 0.0
            continue
        w = st[_MO, i]
        sig = 0.0
        if w > 0.0:
            m1 = st[_MO + 3, i] / w
            sig = math.sqrt(max(st[_MO + 4, i] / w - m1 * m1, 0.0)) / diameter
        star = max(sig + frac * (sig - st[_SG, i]), 0.0)
        st[_SG, i], st[_SG + 1, i] = sig, star
        if nt > 1:
            a = math.sqrt(2.0) * star
            if a <= tad[0]:
                st[_EX, i] = tcv[0]
            elif a >= tad[nt - 1]:
                st[_EX, i] = tcv[nt - 1]
            else:
                m = 1
                while tad[m] < a:
                    m += 1
                t = (a - tad[m - 1]) / (tad[m] - tad[m - 1])
                st[_EX, i] = tcv[m - 1] + t * (tcv[m] - tcv[m - 1])
        if mode == 1.0:
            cp[_AM, i] = 2.3 * star + 1.7 * star * star
        elif mode == 2.0:
            cp[_AM, i] = 1.043 * (2.0 * star) ** 0.65


@njit(cache=True, nogil=True)
def run_steps(n_steps, time0, count0, dims, flags, al, buf, a_prev,
              q_cols, q_vals, q_w, c_pts, k_pts, ct, extra, fp, vg,
              bands, pf_ip, pf_ix, pf_d, f_const, dof,
              kind, fac, piv, kl, ku,
              tp, kg_ip, kg_ix, kg_d, st_ip, st_ix, st_d, t_ref, sl_ip, sl_ix, sl_d,
              slt_ip, slt_ix, slt_d, wh, wa, te, sg, tx,
              pp, pvec, cmat, held, lsin, lcos,
              lift_dir, q, q_t, tau_q, half, heo, pq, sq, dto2,
              ep, y_old, e, eswap, m1, m2, amp, scale, vs, vp, h_ip, h_ix, h_d,
              rp, c_start, c_delta, gk_ip, gk_ix, gk_d, gy_ip, gy_ix, gy_d,
              s_st, s_cp, s_par, s_vp, s_tad, s_tcv):
    """Advance the state by up to ``n_steps`` steps; returns (steps done, status, scale
    changed): status 0 all done, 1 the tension variation asks for a refactor after the last
    step done, 2 a current or flow ramp ends at the next step or its matrices are due for a
    rebuild there (Python takes that step). See the module docstring for the order of a step
    and compiled_step.py for the arguments (all arrays and numbers, so that a call unboxes
    fast)."""
    n, nt, nn, ng = dims[0], dims[1], dims[2], dims[3]
    am, predict, dt = al[0], al[1], al[2]
    am1 = 1.0 - am
    u2, u3, v2, v3 = al[3], al[4], al[5], al[6]
    kg = (kg_ip, kg_ix, kg_d)
    fb = (st_ip, st_ix, st_d, t_ref, sl_ip, sl_ix, sl_d, slt_ip, slt_ix, slt_d, wh, wa, te,
          sg)
    pmat = (cmat, held, lsin, lcos)
    osc = (q, q_t, tau_q, half, heo, pq, sq, dto2)
    hat = (h_ip, h_ix, h_d)
    has_extra, has_dof, has_f, ten_on, viv_on, top_on = (flags[0], flags[1], flags[2],
                                                         flags[3], flags[4], flags[5])
    sync_on = flags[6]
    lift_q = np.empty(nn)
    w = buf.shape[1]
    fo = 4 * n
    vstar = np.empty((2, nt))
    y = np.empty((2, n))
    f_last = np.zeros(2)
    rows = (n, nt)   # plane 1 carries no axial block: its rows past n_t stay zero
    scale_changed = False
    done = 0
    status = 0
    cur_ramp, flow_ramp = rp[0] > 0.0, rp[1] > 0.0
    fw = np.empty(nt)     # scratch of the flow correction: u* + a1 v*, v*, K_g fw, G v*
    fv = np.empty(nt)
    fk = np.empty(nt)
    fg = np.empty(nt)
    for _ in range(n_steps):
        t = time0 + (count0 + done) * dt
        flow_corr = False
        ck = 0.0
        cg = 0.0
        if cur_ramp or flow_ramp:
            t_mid = t + rp[2]
            if (cur_ramp and t_mid >= rp[4]) or (flow_ramp and t_mid >= rp[6]):
                status = 2     # a ramp ends at this step: its end is Python's
                break
            if flow_ramp:
                sf = min(max((t_mid - rp[5]) / (rp[6] - rp[5]), 0.0), 1.0)
                u_now = (rp[7] + (rp[8] - rp[7]) * sf) / rp[9]
                if abs(u_now - rp[10]) > rp[11]:
                    status = 2     # the matrices are due for a rebuild at this step
                    break
                flow_corr = u_now != rp[10]
                ck = -rp[12] * (u_now * u_now - rp[10] * rp[10])
                cg = 2.0 * rp[12] * (u_now - rp[10])
            if cur_ramp:
                sc = min(max((t_mid - rp[3]) / (rp[4] - rp[3]), 0.0), 1.0)
                for p in range(2):
                    for g in range(ng):
                        c_pts[p, g] = c_start[p, g] + c_delta[p, g] * sc
        # the drag predictor v* and its value at the Gauss points
        for p in range(2):
            for i in range(nt):
                a_t = buf[p, 2 * n + i]
                vstar[p, i] = (a_t * am1 + a_prev[p, i] * am) * predict + buf[p, n + i]
                a_prev[p, i] = a_t
        # v* at the points (4 DOFs per point: q_cols, q_vals (n_g, 4)), the drag there and
        # its consistent DOF loads Q^T diag(w) f_p scattered into the right-hand side
        for p in range(2):
            for i in range(n):
                y[p, i] = f_const[p, i]
        if flow_corr:
            # the flow terms' change since the matrices were built, at the predicted state
            # of t_{n+1-af}: -(ck K_g(1) (u* + a1 v*) + cg G(1) v*) (dynamic_system's
            # flow_change_force), into the transverse rows of both planes
            tau, ht2, a1 = rp[2], rp[14], rp[13]
            for p in range(2):
                for i in range(nt):
                    u_, v_, a_ = buf[p, i], buf[p, n + i], buf[p, 2 * n + i]
                    fv[i] = v_ + tau * a_
                    fw[i] = (u_ + tau * v_ + ht2 * a_) + a1 * fv[i]
                    fk[i] = 0.0
                    fg[i] = 0.0
                csr_matvec_add(gk_ip, gk_ix, gk_d, fw, fk, nt)
                csr_matvec_add(gy_ip, gy_ix, gy_d, fv, fg, nt)
                for i in range(nt):
                    y[p, i] += -(ck * fk[i] + cg * fg[i])
        for g in range(ng):
            c0, c1, c2, c3 = q_cols[g, 0], q_cols[g, 1], q_cols[g, 2], q_cols[g, 3]
            s0, s1, s2, s3 = q_vals[g, 0], q_vals[g, 1], q_vals[g, 2], q_vals[g, 3]
            g0 = s0 * vstar[0, c0] + s1 * vstar[0, c1] + s2 * vstar[0, c2] + s3 * vstar[0, c3]
            g1 = s0 * vstar[1, c0] + s1 * vstar[1, c1] + s2 * vstar[1, c2] + s3 * vstar[1, c3]
            vg[0, g] = g0
            vg[1, g] = g1
            r0 = c_pts[0, g] - g0
            r1 = c_pts[1, g] - g1
            sp_ = math.sqrt(r0 * r0 + r1 * r1) * k_pts[g]
            f0 = r0 * sp_ + g0 * ct[g]
            f1 = r1 * sp_ + g1 * ct[g]
            if has_extra:
                f0 += extra[0, g]
                f1 += extra[1, g]
            fp[0, g] = f0
            fp[1, g] = f1
            w0 = f0 * q_w[g]
            w1 = f1 * q_w[g]
            y[0, c0] += s0 * w0
            y[0, c1] += s1 * w0
            y[0, c2] += s2 * w0
            y[0, c3] += s3 * w0
            y[1, c0] += s0 * w1
            y[1, c1] += s1 * w1
            y[1, c2] += s2 * w1
            y[1, c3] += s3 * w1
        # the hooks' loads
        if has_f:
            buf[:, fo:] = 0.0
        if has_dof:
            dof[:, :] = 0.0
        d = 0.0
        if ten_on:
            d = _tension_before(t, tp, buf, n, nt, dof, kg, fb, tx, fk)
        if viv_on:
            for k in range(nn):
                lift_q[k] = q_t[k] * tau_q[k] + q[k]
            for p in range(2):
                for k in range(nn):
                    buf[p, fo + k] += lift_dir[p, k] * lift_q[k]
        if sync_on:
            _sync_before(buf, n, fo, vstar, s_st, s_cp, s_par, s_vp)
        if top_on:
            f_last[0] = buf[0, w - 1]
            f_last[1] = buf[1, w - 1]
            _top_before(t, pp, pvec, pmat, f_last, dof)
            buf[0, w - 1] = f_last[0]
            buf[1, w - 1] = f_last[1]
        # the structural step: right-hand side, solve, update
        if has_dof:
            for p in range(2):
                for i in range(rows[p]):
                    y[p, i] += dof[p, i]
        band3_matvec_add(bands, buf[0], y[0], n, n)
        band3_matvec_add(bands, buf[1], y[1], n, nt)
        if has_f:
            csr_matvec_add2(pf_ip, pf_ix, pf_d, buf[0, fo:], buf[1, fo:], y[0], y[1], n, nt)
        if kind == 0:
            if fac.shape[0] == 4:
                cholesky_solve_b3(fac, piv, y[0], y[1], n, nt)
            else:
                cholesky_solve2(fac, piv, y[0], y[1], n, nt)
        else:
            lu_solve(fac, piv, kl, ku, y[0], n)
            lu_solve(fac, piv, kl, ku, y[1], nt)
        for p in range(2):
            m = rows[p]
            for i in range(m):
                an = y[p, i]
                u, v, a = buf[p, i], buf[p, n + i], buf[p, 2 * n + i]
                buf[p, 3 * n + i] = an
                buf[p, i] = u + dt * v + u2 * a + u3 * an
                buf[p, n + i] = v + v2 * a + v3 * an
                buf[p, 2 * n + i] = an
        done += 1
        # the hooks' updates
        if viv_on:
            if _viv_after(buf, n, osc, ep, y_old, e, eswap, m1, m2, vs, vp, amp, scale,
                          hat, k_pts):
                scale_changed = True
        if sync_on:
            _sync_after(buf, n, s_st, s_cp, s_par, s_vp, s_tad, s_tcv)
        if ten_on and abs(d) > tp[5]:
            status = 1
            break
    return done, status, scale_changed
