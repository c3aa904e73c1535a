"""Compiled stiff integrator for the master equation of Model A (eq. 2). Private: no numba in
the API (:mod:`.meanfield` calls it as ``method="rodas4"``).

The method is RODAS4, the stiffly accurate, L-stable Rosenbrock method of order 4 with six
stages and an embedded method of order 3 (E. Hairer and G. Wanner, *Solving Ordinary
Differential Equations II*, 2nd ed., Springer 1996, section IV.7, and their code RODAS), in
the form of their eq. (7.25) that needs neither J-products nor J-free stages:

    (1/(h gamma) I - J) K_i = f(y + sum_j a_ij K_j) + sum_j (c_ij / h) K_j,
    y_new = y + sum_i m_i K_i,   error estimate K_6,

with the exact Jacobian J of eq. (2) at the start of the step (a Rosenbrock method needs it
exact for its order). Eq. (2) for a rule that factorises is ``f(y) = S(c) y`` with the four
scalars ``c = scal_w @ y`` (m_A, m_B, W_A, W_B; :func:`._meanfield_kernels.rhs`), so

    J = S(c) + U V^T,   U[:, j] = S_j y,   V = scal_w^T,

where ``S(c) = sum_j c_j S_j`` couples each patch state only to its neighbours in (a, b)
(one agent more or less): a band matrix, bandwidth about K/2 on the A/B-mirror orbits, and
U V^T has rank 4. Since c >= 0 and every S_j is a generator (off-diagonal >= 0, weighted
column sums 0), ``A = 1/(h gamma) I - S(c)`` is a non-singular M-matrix: it is factorised
in band storage *without pivoting* (stable for an M-matrix) in O(n K^2), and the rank-4
part is added by the Sherman-Morrison-Woodbury formula,

    (A - U V^T)^-1 r = A^-1 r + Z (I_4 - V^T Z)^-1 V^T A^-1 r,   Z = A^-1 U.

No pivoting also keeps the solution graded: the components that decide escape from the
jammed state (1e-14 and smaller) are never mixed with the O(1) ones through a row swap,
so every component keeps its relative accuracy (the error is weighed per component by
``atol + rtol |y_i|``, as in Dormand-Prince).

The last component of ``y`` is the quadrature ``I = integral of x dt``; its row of J is
``(wx, 0)``, so its stage values follow from those of F without a solve.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._meanfield_kernels import rhs

# RODAS4 (Hairer & Wanner 1996, code RODAS): gamma, a_ij (row-wise), c_ij (row-wise), m_i.
_GAMMA = 0.25
_A = np.array([
    1.544, 0.9466785280815826, 0.2557011698983284, 3.314825187068521, 2.896124015972201,
    0.9986419139977817, 1.221224509226641, 6.019134481288629, 12.53708332932087,
    -0.687886036105895, 1.221224509226641, 6.019134481288629, 12.53708332932087,
    -0.687886036105895, 1.0,
])
_C = np.array([
    -5.6688, -2.430093356833875, -0.2063599157091915, -0.1073529058151375,
    -9.594562251023355, -20.47028614809616, 7.496443313967647, -10.24680431464352,
    -33.99990352819905, 11.7089089320616, 8.083246795921522, -7.981132988064893,
    -31.52159432874371, 16.31930543123136, -6.058818238834054,
])
_M = np.array([1.221224509226641, 6.019134481288629, 12.53708332932087, -0.687886036105895,
               1.0, 1.0])
_STAGES = 6
_ORDER_ERR = 4.0  # the error estimate K_6 is O(h^4): step factor err^(-1/4)


@njit(cache=True)
def band_width(n, in_ptr, in_src):
    """(lower, upper) bandwidth of S(c): the largest i - src and src - i of any inflow."""
    lo = 0
    up = 0
    for i in range(n):
        for k in range(in_ptr[i], in_ptr[i + 1]):
            d = i - in_src[k]
            if d > lo:
                lo = d
            if -d > up:
                up = -d
    return lo, up


@njit(cache=True)
def build(y, inv_hg, scal_w, exit_w, in_ptr, in_src, in_type, in_w, bl, ab, U):
    """``A = inv_hg I - S(c)`` in band storage (``ab[i, j - i + bl] = A[i, j]``) and the
    columns ``U[:, j] = S_j y`` of the rank-4 part of the Jacobian of eq. (2)."""
    m = U.shape[0]
    c0 = 0.0
    c1 = 0.0
    c2 = 0.0
    c3 = 0.0
    for i in range(m):
        f = y[i]
        c0 += scal_w[0, i] * f
        c1 += scal_w[1, i] * f
        c2 += scal_w[2, i] * f
        c3 += scal_w[3, i] * f
    c = (c0, c1, c2, c3)
    ab[:, :] = 0.0
    for i in range(m):
        e0 = exit_w[0, i]
        e1 = exit_w[1, i]
        e2 = exit_w[2, i]
        e3 = exit_w[3, i]
        ab[i, bl] = inv_hg + e0 * c0 + e1 * c1 + e2 * c2 + e3 * c3
        yi = y[i]
        U[i, 0] = -e0 * yi
        U[i, 1] = -e1 * yi
        U[i, 2] = -e2 * yi
        U[i, 3] = -e3 * yi
        for k in range(in_ptr[i], in_ptr[i + 1]):
            s = in_src[k]
            j = in_type[k]
            ab[i, s - i + bl] -= c[j] * in_w[k]
            U[i, j] += in_w[k] * y[s]


@njit(cache=True)
def band_lu(ab, bl, bu):
    """In-place LU of a band matrix without pivoting (``L`` unit lower, below the diagonal).

    Row-oriented: the updates of row i by pivot row k run over contiguous storage."""
    n = ab.shape[0]
    for k in range(n):
        piv = ab[k, bl]
        jn = min(n - 1 - k, bu)  # columns k+1 .. k+jn of the pivot row
        for i in range(k + 1, min(n, k + bl + 1)):
            off = k - i + bl  # ab[i, off + d] = A[i, k + d]
            lik = ab[i, off] / piv
            ab[i, off] = lik
            if lik != 0.0:
                for d in range(1, jn + 1):
                    ab[i, off + d] -= lik * ab[k, bl + d]


@njit(cache=True)
def band_solve(ab, bl, bu, x):
    """Solve ``A x = b`` in place (x holds b) with the factors of :func:`band_lu`."""
    n = ab.shape[0]
    for i in range(n):
        acc = x[i]
        j0 = max(0, i - bl)
        off = j0 - i + bl
        for d in range(i - j0):
            acc -= ab[i, off + d] * x[j0 + d]
        x[i] = acc
    for i in range(n - 1, -1, -1):
        acc = x[i]
        jn = min(n - 1 - i, bu)
        for d in range(1, jn + 1):
            acc -= ab[i, bl + d] * x[i + d]
        x[i] = acc / ab[i, bl]


@njit(cache=True)
def _solve(ab, bl, bu, Z, Minv, scal_w, rows, wx, inv_hg, r, out, v):
    """The stage solve ``(inv_hg I - J) out = r`` on F (Woodbury) and the quadrature
    (``v``: work space of length 8)."""
    m = Z.shape[0]
    p = rows.shape[0]
    for i in range(m):
        out[i] = r[i]
    band_solve(ab, bl, bu, out)
    for a in range(p):
        ra = rows[a]
        acc = 0.0
        for i in range(m):
            acc += scal_w[ra, i] * out[i]
        v[a] = acc
    for a in range(p):
        acc = 0.0
        for b in range(p):
            acc += Minv[a, b] * v[b]
        v[4 + a] = acc
    X = 0.0
    for i in range(m):
        o = out[i]
        for a in range(p):
            o += Z[i, a] * v[4 + a]
        out[i] = o
        X += wx[i] * o
    out[m] = (r[m] + X) / inv_hg


@njit(cache=True)
def _invert_small(M, p, out):
    """``out[:p, :p] = M[:p, :p]^-1`` by Gauss-Jordan with partial pivoting (p <= 4; M is
    overwritten)."""
    for a in range(p):
        for b in range(p):
            out[a, b] = 1.0 if a == b else 0.0
    for k in range(p):
        piv = k
        for i in range(k + 1, p):
            if abs(M[i, k]) > abs(M[piv, k]):
                piv = i
        if piv != k:
            for j in range(p):
                M[k, j], M[piv, j] = M[piv, j], M[k, j]
                out[k, j], out[piv, j] = out[piv, j], out[k, j]
        d = M[k, k]
        for j in range(p):
            M[k, j] /= d
            out[k, j] /= d
        for i in range(p):
            if i != k:
                f = M[i, k]
                if f != 0.0:
                    for j in range(p):
                        M[i, j] -= f * M[k, j]
                        out[i, j] -= f * out[k, j]


@njit(cache=True)
def _factor(y, h, scal_w, exit_w, in_ptr, in_src, in_type, in_w, rows, bl, bu, ab, U, Z,
            Minv, Mw):
    """Factorise ``1/(h gamma) I - J(y)``: band LU of A, Z = A^-1 U (the columns ``rows``
    of U), and ``(I - V^T Z)^-1`` (``Mw``: 4 x 4 work space)."""
    m = U.shape[0]
    p = rows.shape[0]
    inv_hg = 1.0 / (h * _GAMMA)
    build(y, inv_hg, scal_w, exit_w, in_ptr, in_src, in_type, in_w, bl, ab, U)
    band_lu(ab, bl, bu)
    for a in range(p):
        ja = rows[a]
        for i in range(m):
            Z[i, a] = U[i, ja]
        band_solve(ab, bl, bu, Z[:, a])
    for a in range(p):
        for b in range(p):
            acc = 0.0
            for i in range(m):
                acc += scal_w[rows[a], i] * Z[i, b]
            Mw[a, b] = (1.0 if a == b else 0.0) - acc
    _invert_small(Mw, p, Minv)
    return inv_hg


@njit(cache=True)
def rodas4_advance(y, t, t_stop, h, rtol, atol, max_steps, rows,
                   scal_w, exit_w, in_ptr, in_src, in_type, in_w, wx):
    """Adaptive RODAS4 on eq. (2) from t towards t_stop (lands on it exactly), in place.

    ``rows``: the scalars of eq. (2) whose rank-1 terms of J are kept. A scalar that is
    conserved (m_A = sum F a/K when every A may leave) may be left out: every stage
    increment K_i keeps the conserved quantities, so its term ``(S_j y)(scal_w[j] . K_i)``
    vanishes and the stage equations have the same solution without it.

    Each component's error is weighed by ``atol + rtol max(|y_i|, |y_new,i|)`` and the
    largest ratio must be <= 1 (as in :func:`._meanfield_kernels.dp5_advance`). Returns
    (t, h, steps_taken, rejected, ok); ok = 0 if max_steps ran out first, -1 if the step
    size underflowed.
    """
    mm = y.shape[0]
    m = mm - 1
    bl, bu = band_width(m, in_ptr, in_src)
    ab = np.empty((m, bl + bu + 1))
    U = np.empty((m, 4))
    Zt = np.empty((4, m))
    Z = Zt.T  # columns contiguous: each is solved in place
    Minv = np.empty((4, 4))
    Mw = np.empty((4, 4))
    v = np.empty(8)
    K = np.empty((_STAGES, mm))
    ys = np.empty(mm)
    fs = np.empty(mm)
    ynew = np.empty(mm)
    steps = 0
    rejected = 0
    after_reject = False
    while t < t_stop:
        if steps >= max_steps:
            return t, h, steps, rejected, 0
        last = False
        if t + h >= t_stop:
            hh = t_stop - t
            last = True
        else:
            hh = h
        inv_hg = _factor(y, hh, scal_w, exit_w, in_ptr, in_src, in_type, in_w, rows, bl, bu,
                         ab, U, Z, Minv, Mw)
        for s in range(_STAGES):
            base = s * (s - 1) // 2
            for i in range(mm):
                acc = y[i]
                for j in range(s):
                    acc += _A[base + j] * K[j, i]
                ys[i] = acc
            rhs(ys, scal_w, exit_w, in_ptr, in_src, in_type, in_w, wx, fs)
            for i in range(mm):
                acc = fs[i]
                for j in range(s):
                    acc += (_C[base + j] / hh) * K[j, i]
                fs[i] = acc
            _solve(ab, bl, bu, Z, Minv, scal_w, rows, wx, inv_hg, fs, K[s], v)
        err = 0.0
        for i in range(mm):
            acc = y[i]
            for j in range(_STAGES):
                acc += _M[j] * K[j, i]
            ynew[i] = acc
            scale = atol + rtol * max(abs(y[i]), abs(acc))
            r = abs(K[_STAGES - 1, i]) / scale
            if r > err:
                err = r
        steps += 1
        if err <= 1.0:
            t = t_stop if last else t + hh
            for i in range(mm):
                y[i] = ynew[i]
            fac = 6.0 if err == 0.0 else min(6.0, max(0.2, 0.9 * err ** (-1.0 / _ORDER_ERR)))
            if after_reject:
                fac = min(fac, 1.0)
            after_reject = False
            if not last or fac < 1.0:
                h = hh * fac
        else:
            rejected += 1
            after_reject = True
            h = hh * max(0.2, 0.9 * err ** (-1.0 / _ORDER_ERR))
            if h < 1e-14 * max(1.0, abs(t)):
                return t, h, steps, rejected, -1
    return t, h, steps, rejected, 1


@njit(cache=True)
def jacobian_dense(y, scal_w, exit_w, in_ptr, in_src, in_type, in_w, wx, J):
    """The exact Jacobian of eq. (2) with the quadrature, dense: ``J[:m, :m] = S(c) + U V^T``
    (band part and rank-4 part, as in :func:`build`), ``J[m, :m] = wx``, ``J[:, m] = 0``."""
    m = y.shape[0] - 1
    c0 = 0.0
    c1 = 0.0
    c2 = 0.0
    c3 = 0.0
    for i in range(m):
        f = y[i]
        c0 += scal_w[0, i] * f
        c1 += scal_w[1, i] * f
        c2 += scal_w[2, i] * f
        c3 += scal_w[3, i] * f
    c = (c0, c1, c2, c3)
    u = np.empty(4)
    for i in range(m):
        yi = y[i]
        u[0] = -exit_w[0, i] * yi
        u[1] = -exit_w[1, i] * yi
        u[2] = -exit_w[2, i] * yi
        u[3] = -exit_w[3, i] * yi
        for k in range(in_ptr[i], in_ptr[i + 1]):
            u[in_type[k]] += in_w[k] * y[in_src[k]]
        for j in range(m):
            J[i, j] = (u[0] * scal_w[0, j] + u[1] * scal_w[1, j] + u[2] * scal_w[2, j]
                       + u[3] * scal_w[3, j])
        J[i, i] -= (exit_w[0, i] * c0 + exit_w[1, i] * c1 + exit_w[2, i] * c2
                    + exit_w[3, i] * c3)
        for k in range(in_ptr[i], in_ptr[i + 1]):
            J[i, in_src[k]] += c[in_type[k]] * in_w[k]
        J[i, m] = 0.0
    for j in range(m):
        J[m, j] = wx[j]
    J[m, m] = 0.0
