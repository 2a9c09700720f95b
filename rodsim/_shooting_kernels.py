"""Compiled kernels of the shooting solver (:mod:`rodsim.shooting`): RK4 on the continuum rod.

The continuum equations (the study's Eqs. 7-8) with dead loads::

    p' = R v,   R' = R [u]x,   n' = -f,   m' = n x p' (- l, zero here)
    v = e3 + sigma0 + K^-1 R^T n,   u = kappa0 + B^-1 R^T m

``R`` has the directors as columns (``R = Q^T`` of :mod:`rodsim.kernels`), ``n, m`` are lab
vectors, the clamp fixes ``p(0), R(0)`` and the free tip has ``n(L)`` = tip force, ``m(L)`` =
tip moment. As in the discrete solver the force balance is solved in closed form: with dead
loads ``n(s) = F_tip + int_s^L f`` is known (piecewise linear, one slope per module), so the
boundary value problem has three unknowns, the clamp moment ``m(0)``, and three residuals,
``m(L) - M_tip``. Each residual evaluation is one RK4 pass over a grid of ``steps`` steps that
has a node on every module boundary (the stiffness and rest strains jump there), so the
scheme is fourth order in the step. The Jacobian ``dm(L)/dm(0)`` comes from the variational
equations integrated alongside (the continuum's linearisation integrated by the same RK4
steps: the RK4 map's derivative to O(h^4), since the stages' ``R`` satisfy ``dR = R
[dtheta]`` only to that order; exact derivatives take differences of passes,
:mod:`rodsim.sensitivity`)::

    dtheta' = du - u x dtheta,  du = B^-1 ((R^T m) x dtheta + R^T dm)
    dm'     = R ((R^T n) x (dtheta x v + K^-1 ((R^T n) x dtheta)))

(``dR = R [dtheta]x``, rotation in the material frame), and is reused along a path as long as
it contracts the residual (a chord Newton step costs one plain RK4 pass, a fresh Jacobian
four).

Output at the rod's nodes and element midpoints: cubic Hermite interpolation of the RK4
states and their derivatives between the step nodes (fourth order, like the integration);
the interpolated frames are made orthonormal by a polar (Newton-Schulz) iteration.

The data of a solve: ``cbasis`` (the continuum loads of the base and each unit load, see
:func:`rodsim.shooting.continuum_basis`), ``grid = (starts, sizes, module, module_end)`` of
the RK4 steps, ``rod_c = (base_position, R0, 1/B, 1/K)`` per module, and ``loads``, the loads
at one case as :func:`combine_loads` fills them. Kernels called from one place are inlined
there (see "Compile cost" in :mod:`rodsim.kernels`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rodsim.kernels import (
    STATUS_LINE_SEARCH,
    STATUS_MAX_ITER,
    STATUS_NOT_FINITE,
    STATUS_OK,
    STATUS_SINGULAR,
    _inverse3,
    jacobian_store,
    loads_at,
    next_load_step,
    next_target,
    plain,
)
from rodsim.path import secant_ratio
from rodsim.stability import stability
from rodsim.status import StabilityTest

#: The state: p (3), R row-major (9), m (3); then per Jacobian column dtheta (3), dm (3).
BASE = 15
FULL = BASE + 18
#: Halvings of a Newton step before it counts as failed (then the load is continued in
#: smaller steps: far from the solution the shooting map may fold, where backtracking stalls).
LINE_SEARCH_HALVINGS = 8
#: Newton trials integrate the variational equations too while the residual is above this
#: many tolerances (the next iteration will need the Jacobian there).
FULL_TRIAL_RESIDUAL = 1e4
#: A chord step (with a Jacobian from an earlier state) is kept when it shrinks the residual
#: at least by this factor; else the Jacobian is recomputed.
CHORD_CONTRACTION = 0.25
#: The conjugate-point test certifies a state stable when ``det T`` stays above this along the
#: rod (:func:`conjugate_pass`). Its zeros are the conjugate points, but a double one (a rod
#: with two equal bending stiffnesses, both planes critical at once) touches zero without a
#: sign change; near zero the discrete tangent decides. On a column of equal stiffnesses
#: ``det T = cos^2(pi/2 sqrt(P/P_cr))``: the tangent takes over above 0.73 P_cr.
CONJUGATE_MARGIN = 0.05
#: ... and when no entry of ``T`` changes by more than this over one RK4 step, relative to the
#: largest entry (the step nodes resolve ``T``; a pair of conjugate points between two nodes
#: would need it to swing by more).
CONJUGATE_RESOLUTION = 0.25
# numba reads module globals as compile-time constants: plain ints named after StabilityTest
TEST_CONJUGATE = int(StabilityTest.CONJUGATE_POINTS)
TEST_TANGENT = int(StabilityTest.DISCRETE_TANGENT)
TEST_FALLBACK = int(StabilityTest.TANGENT_FALLBACK)


@njit(cache=True)
def combine_loads(cbasis, p, lengths, out):
    """Loads at parameters ``p`` into ``out = (tip_force, tip_moment, f (M,3), kappa0 (M,3),
    sigma0 (M,3), n_end (M,3))``; ``n_end[k]`` is the internal force at module k's far end."""
    tip_force, tip_moment, force, kappa0, sigma0 = cbasis
    F, M, f, k0, s0, n_end = out
    F[:] = 0.0
    M[:] = 0.0
    f[:] = 0.0
    k0[:] = 0.0
    s0[:] = 0.0
    for q in range(p.shape[0]):
        w = p[q]
        if w == 0.0:
            continue
        for a in range(3):
            F[a] += w * tip_force[q, a]
            M[a] += w * tip_moment[q, a]
        for k in range(f.shape[0]):
            for a in range(3):
                f[k, a] += w * force[q, k, a]
                k0[k, a] += w * kappa0[q, k, a]
                s0[k, a] += w * sigma0[q, k, a]
    nm = f.shape[0]
    for a in range(3):
        n_end[nm - 1, a] = F[a]
    for k in range(nm - 2, -1, -1):
        for a in range(3):
            n_end[k, a] = n_end[k + 1, a] + f[k + 1, a] * lengths[k + 1]


@njit(cache=True, inline="always")
def _module_constants(loads, binv, kinv, k):
    """Module ``k``'s ``(kappa0, sigma0, 1/B, 1/K)`` as one 12-tuple of scalars."""
    k0 = loads[3]
    s0 = loads[4]
    return (
        k0[k, 0], k0[k, 1], k0[k, 2], s0[k, 0], s0[k, 1], s0[k, 2],
        binv[k, 0], binv[k, 1], binv[k, 2], kinv[k, 0], kinv[k, 1], kinv[k, 2],
    )  # fmt: skip


@njit(cache=True, inline="always")
def _strains(y, n, c):
    """Material moment and force ``R^T m``, ``R^T n`` and the strains ``u``, ``v`` of the state
    ``y`` (the 15 values p, R row-major, m) where the internal force is ``n`` (3-tuple);
    ``c`` from :func:`_module_constants`. Returns the four 3-tuples."""
    nx, ny, nz = n
    r00, r01, r02 = y[3], y[4], y[5]
    r10, r11, r12 = y[6], y[7], y[8]
    r20, r21, r22 = y[9], y[10], y[11]
    mx, my, mz = y[12], y[13], y[14]
    mm = (
        r00 * mx + r10 * my + r20 * mz,
        r01 * mx + r11 * my + r21 * mz,
        r02 * mx + r12 * my + r22 * mz,
    )
    nn = (
        r00 * nx + r10 * ny + r20 * nz,
        r01 * nx + r11 * ny + r21 * nz,
        r02 * nx + r12 * ny + r22 * nz,
    )
    u = (c[0] + c[6] * mm[0], c[1] + c[7] * mm[1], c[2] + c[8] * mm[2])
    v = (c[3] + c[9] * nn[0], c[4] + c[10] * nn[1], 1.0 + c[5] + c[11] * nn[2])
    return mm, nn, u, v


@njit(cache=True, inline="always")
def _derivative(y, n, u, v):
    """The state's derivative (15-tuple) from its strains: ``p' = R v``, ``R' = R [u]x`` (column
    j of R' is R (u x e_j)), ``m' = n x p'``."""
    nx, ny, nz = n
    r00, r01, r02 = y[3], y[4], y[5]
    r10, r11, r12 = y[6], y[7], y[8]
    r20, r21, r22 = y[9], y[10], y[11]
    u0, u1, u2 = u
    v0, v1, v2 = v
    px = r00 * v0 + r01 * v1 + r02 * v2
    py = r10 * v0 + r11 * v1 + r12 * v2
    pz = r20 * v0 + r21 * v1 + r22 * v2
    return (
        px, py, pz,
        r01 * u2 - r02 * u1, r02 * u0 - r00 * u2, r00 * u1 - r01 * u0,
        r11 * u2 - r12 * u1, r12 * u0 - r10 * u2, r10 * u1 - r11 * u0,
        r21 * u2 - r22 * u1, r22 * u0 - r20 * u2, r20 * u1 - r21 * u0,
        ny * pz - nz * py, nz * px - nx * pz, nx * py - ny * px,
    )  # fmt: skip


@njit(cache=True, inline="always")
def _rhs15(y, n, c):
    """The derivative of the state 15-tuple ``y`` where the internal force is ``n``."""
    _, _, u, v = _strains(y, n, c)
    return _derivative(y, n, u, v)


@njit(cache=True, inline="always")
def _axpy15(y, h, k):
    """``y + h k`` for state 15-tuples (kept in registers: a pass stays off the heap)."""
    return (
        y[0] + h * k[0], y[1] + h * k[1], y[2] + h * k[2], y[3] + h * k[3], y[4] + h * k[4],
        y[5] + h * k[5], y[6] + h * k[6], y[7] + h * k[7], y[8] + h * k[8], y[9] + h * k[9],
        y[10] + h * k[10], y[11] + h * k[11], y[12] + h * k[12], y[13] + h * k[13],
        y[14] + h * k[14],
    )  # fmt: skip


@njit(cache=True, inline="always")
def _rk4_part(y, s, k1, k2, k3, k4, a):
    return y[a] + s * (k1[a] + 2.0 * (k2[a] + k3[a]) + k4[a])


@njit(cache=True, inline="always")
def _rk4_15(y, h, k1, k2, k3, k4):
    """The RK4 update ``y + h/6 (k1 + 2 (k2 + k3) + k4)`` of a state 15-tuple."""
    s = h / 6.0
    return (
        _rk4_part(y, s, k1, k2, k3, k4, 0), _rk4_part(y, s, k1, k2, k3, k4, 1),
        _rk4_part(y, s, k1, k2, k3, k4, 2), _rk4_part(y, s, k1, k2, k3, k4, 3),
        _rk4_part(y, s, k1, k2, k3, k4, 4), _rk4_part(y, s, k1, k2, k3, k4, 5),
        _rk4_part(y, s, k1, k2, k3, k4, 6), _rk4_part(y, s, k1, k2, k3, k4, 7),
        _rk4_part(y, s, k1, k2, k3, k4, 8), _rk4_part(y, s, k1, k2, k3, k4, 9),
        _rk4_part(y, s, k1, k2, k3, k4, 10), _rk4_part(y, s, k1, k2, k3, k4, 11),
        _rk4_part(y, s, k1, k2, k3, k4, 12), _rk4_part(y, s, k1, k2, k3, k4, 13),
        _rk4_part(y, s, k1, k2, k3, k4, 14),
    )  # fmt: skip


@njit(cache=True, inline="always")
def _row(Y, j):
    """Row ``j`` of the step states ``Y`` as a 15-tuple."""
    return (
        Y[j, 0], Y[j, 1], Y[j, 2], Y[j, 3], Y[j, 4], Y[j, 5], Y[j, 6], Y[j, 7], Y[j, 8],
        Y[j, 9], Y[j, 10], Y[j, 11], Y[j, 12], Y[j, 13], Y[j, 14],
    )  # fmt: skip


@njit(cache=True, inline="always")
def _jacobi_column(y, mm, nn, u, v, c, t):
    """The derivative of one column ``t = (dtheta, dm)`` (6-tuple) of the variational
    equations at the state ``y`` (15-tuple or array) with its :func:`_strains` ``mm, nn, u, v``;
    ``c`` from :func:`_module_constants`."""
    r00, r01, r02 = y[3], y[4], y[5]
    r10, r11, r12 = y[6], y[7], y[8]
    r20, r21, r22 = y[9], y[10], y[11]
    mm0, mm1, mm2 = mm
    nn0, nn1, nn2 = nn
    u0, u1, u2 = u
    v0, v1, v2 = v
    b0, b1, b2, q0, q1, q2 = c[6], c[7], c[8], c[9], c[10], c[11]
    t0, t1, t2, dmx, dmy, dmz = t
    # du = B^-1 ((R^T m) x dtheta + R^T dm)
    du0 = b0 * (mm1 * t2 - mm2 * t1 + r00 * dmx + r10 * dmy + r20 * dmz)
    du1 = b1 * (mm2 * t0 - mm0 * t2 + r01 * dmx + r11 * dmy + r21 * dmz)
    du2 = b2 * (mm0 * t1 - mm1 * t0 + r02 * dmx + r12 * dmy + r22 * dmz)
    # w = dtheta x v + K^-1 ((R^T n) x dtheta); dm' = R ((R^T n) x w)
    w0 = t1 * v2 - t2 * v1 + q0 * (nn1 * t2 - nn2 * t1)
    w1 = t2 * v0 - t0 * v2 + q1 * (nn2 * t0 - nn0 * t2)
    w2 = t0 * v1 - t1 * v0 + q2 * (nn0 * t1 - nn1 * t0)
    z0 = nn1 * w2 - nn2 * w1
    z1 = nn2 * w0 - nn0 * w2
    z2 = nn0 * w1 - nn1 * w0
    return (
        du0 - (u1 * t2 - u2 * t1),
        du1 - (u2 * t0 - u0 * t2),
        du2 - (u0 * t1 - u1 * t0),
        r00 * z0 + r01 * z1 + r02 * z2,
        r10 * z0 + r11 * z1 + r12 * z2,
        r20 * z0 + r21 * z1 + r22 * z2,
    )


@njit(cache=True)
def _rhs_variational(y, n, c, dy):
    """Derivative of the state array ``y`` with its three Jacobian columns (33 values) where
    the internal force is ``n``, into ``dy``; ``c`` from :func:`_module_constants`."""
    base = (
        y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7], y[8], y[9], y[10], y[11], y[12],
        y[13], y[14],
    )  # fmt: skip
    mm, nn, u, v = _strains(base, n, c)
    d = _derivative(base, n, u, v)
    for a in range(BASE):
        dy[a] = d[a]
    for col in range(3):
        o = BASE + 6 * col
        t = (y[o], y[o + 1], y[o + 2], y[o + 3], y[o + 4], y[o + 5])
        dt = _jacobi_column(base, mm, nn, u, v, c, t)
        for a in range(6):
            dy[o + a] = dt[a]


@njit(cache=True, inline="always")
def _axpy6(t, h, k):
    """``t + h k`` for 6-tuples (one Jacobi field)."""
    return (
        t[0] + h * k[0], t[1] + h * k[1], t[2] + h * k[2],
        t[3] + h * k[3], t[4] + h * k[4], t[5] + h * k[5],
    )  # fmt: skip


@njit(cache=True, inline="always")
def _rk4_6(t, s, k1, k2, k3, k4):
    """The RK4 update ``t + s (k1 + 2 (k2 + k3) + k4)`` of a 6-tuple (``s = h / 6``)."""
    return (
        _rk4_part(t, s, k1, k2, k3, k4, 0), _rk4_part(t, s, k1, k2, k3, k4, 1),
        _rk4_part(t, s, k1, k2, k3, k4, 2), _rk4_part(t, s, k1, k2, k3, k4, 3),
        _rk4_part(t, s, k1, k2, k3, k4, 4), _rk4_part(t, s, k1, k2, k3, k4, 5),
    )  # fmt: skip


@njit(cache=True, inline="always")
def _fields_rhs(y, n, c, ta, tb, tc):
    """The derivatives of the state 15-tuple ``y`` and of three Jacobi fields (6-tuples) where
    the internal force is ``n``."""
    mm, nn, u, v = _strains(y, n, c)
    return (
        _derivative(y, n, u, v),
        _jacobi_column(y, mm, nn, u, v, c, ta),
        _jacobi_column(y, mm, nn, u, v, c, tb),
        _jacobi_column(y, mm, nn, u, v, c, tc),
    )


@njit(cache=True, inline="always")
def _force(s, k, loads, module_end):
    """The internal force ``n(s)`` in module ``k``: with dead loads it is known in closed
    form, ``n_end[k] + f[k] (s_end - s)``."""
    f = loads[2]
    n_end = loads[5]
    d = module_end[k] - s
    return n_end[k, 0] + f[k, 0] * d, n_end[k, 1] + f[k, 1] * d, n_end[k, 2] + f[k, 2] * d


@njit(cache=True, inline="always")
def _step(j, grid, rod_c, loads):
    """RK4 step ``j``: its size, its module's constants and the internal force at its start,
    middle and end."""
    starts, sizes, module, module_end = grid
    k = module[j]
    h = sizes[j]
    s = starts[j]
    c = _module_constants(loads, rod_c[2], rod_c[3], k)
    n0 = _force(s, k, loads, module_end)
    return h, c, n0, _force(s + 0.5 * h, k, loads, module_end), _force(s + h, k, loads, module_end)


@njit(cache=True, inline="always")
def _shoot_base(x, grid, rod_c, loads, Y):
    """The RK4 pass of :func:`shoot` without the variational equations, its state held in
    scalars (twice as fast as through arrays); returns the tip state (15-tuple)."""
    p0, R0 = rod_c[0], rod_c[1]
    y = (
        p0[0], p0[1], p0[2], R0[0, 0], R0[0, 1], R0[0, 2], R0[1, 0], R0[1, 1], R0[1, 2],
        R0[2, 0], R0[2, 1], R0[2, 2], x[0], x[1], x[2],
    )  # fmt: skip
    for a in range(BASE):
        Y[0, a] = y[a]
    for j in range(grid[0].shape[0]):
        h, c, n0, nh, n1 = _step(j, grid, rod_c, loads)
        k1 = _rhs15(y, n0, c)
        k2 = _rhs15(_axpy15(y, 0.5 * h, k1), nh, c)
        k3 = _rhs15(_axpy15(y, 0.5 * h, k2), nh, c)
        k4 = _rhs15(_axpy15(y, h, k3), n1, c)
        y = _rk4_15(y, h, k1, k2, k3, k4)
        for a in range(BASE):
            Y[j + 1, a] = y[a]
    return y


@njit(cache=True)
def shoot(x, var, grid, rod_c, loads, work, Y, residual, J):
    """One RK4 pass from the clamp with clamp moment ``x`` (lab, N m): the tip moment residual
    ``m(L) - M_tip`` into ``residual`` and, with ``var``, its Jacobian into ``J``. ``Y`` (S+1,
    15) gets the states at the step nodes. Returns False when the state is not finite."""
    M = loads[1]
    if not var:
        tip = _shoot_base(x, grid, rod_c, loads, Y)
        for a in range(3):
            residual[a] = tip[12 + a] - M[a]
        return np.isfinite(residual[0] + residual[1] + residual[2])
    base_position, R0 = rod_c[0], rod_c[1]
    y, yt, k1, k2, k3, k4 = work[:6]
    y[:] = 0.0
    for a in range(3):
        y[a] = base_position[a]
        y[12 + a] = x[a]
        for b in range(3):
            y[3 + 3 * a + b] = R0[a, b]
    for col in range(3):
        y[BASE + 6 * col + 3 + col] = 1.0
    for a in range(BASE):
        Y[0, a] = y[a]
    for j in range(grid[0].shape[0]):
        h, c, n0, nh, n1 = _step(j, grid, rod_c, loads)
        _rhs_variational(y, n0, c, k1)
        for a in range(FULL):
            yt[a] = y[a] + 0.5 * h * k1[a]
        _rhs_variational(yt, nh, c, k2)
        for a in range(FULL):
            yt[a] = y[a] + 0.5 * h * k2[a]
        _rhs_variational(yt, nh, c, k3)
        for a in range(FULL):
            yt[a] = y[a] + h * k3[a]
        _rhs_variational(yt, n1, c, k4)
        sixth = h / 6.0
        for a in range(FULL):
            y[a] += sixth * (k1[a] + 2.0 * (k2[a] + k3[a]) + k4[a])
        for a in range(BASE):
            Y[j + 1, a] = y[a]
    for a in range(3):
        residual[a] = y[12 + a] - M[a]
    for col in range(3):
        for a in range(3):
            J[a, col] = y[BASE + 6 * col + 3 + a]
    return np.isfinite(residual[0] + residual[1] + residual[2])


@njit(cache=True)
def _norm_inf(r):
    return max(abs(r[0]), abs(r[1]), abs(r[2]))


@njit(cache=True, inline="always")
def _broyden(Jinv, alpha, dx, r, rt):
    """Good Broyden update of the inverse Jacobian after the step ``alpha dx`` that took the
    residual from ``r`` to ``rt`` (Sherman-Morrison): the chord steps along a path then
    converge superlinearly."""
    d0, d1, d2 = rt[0] - r[0], rt[1] - r[1], rt[2] - r[2]
    h0 = Jinv[0, 0] * d0 + Jinv[0, 1] * d1 + Jinv[0, 2] * d2
    h1 = Jinv[1, 0] * d0 + Jinv[1, 1] * d1 + Jinv[1, 2] * d2
    h2 = Jinv[2, 0] * d0 + Jinv[2, 1] * d1 + Jinv[2, 2] * d2
    s0, s1, s2 = alpha * dx[0], alpha * dx[1], alpha * dx[2]
    denom = s0 * h0 + s1 * h1 + s2 * h2
    if denom == 0.0 or not np.isfinite(denom):
        return
    # (s - H dr) (s^T H) / (s^T H dr)
    row0 = s0 * Jinv[0, 0] + s1 * Jinv[1, 0] + s2 * Jinv[2, 0]
    row1 = s0 * Jinv[0, 1] + s1 * Jinv[1, 1] + s2 * Jinv[2, 1]
    row2 = s0 * Jinv[0, 2] + s1 * Jinv[1, 2] + s2 * Jinv[2, 2]
    for a, diff in enumerate(((s0 - h0) / denom, (s1 - h1) / denom, (s2 - h2) / denom)):
        Jinv[a, 0] += diff * row0
        Jinv[a, 1] += diff * row1
        Jinv[a, 2] += diff * row2


@njit(cache=True)
def newton(
    x, grid, rod_c, loads, work, Y, Jinv, have_jacobian, tolerance, max_iterations, max_step
):
    """Newton on the tip moment residual in the clamp moment ``x`` (updated in place).

    ``Jinv`` holds the inverse Jacobian of an earlier state when ``have_jacobian[0]`` is 1: a
    chord step with it is tried first and kept while it contracts the residual by
    :data:`CHORD_CONTRACTION`; else the Jacobian is recomputed here. Steps are capped at
    ``max_step`` (N m) and backtracked until the residual decreases. Returns ``(status,
    iterations, residual)``; on success ``Y`` holds the trajectory of ``x``."""
    vectors, J = work[6], work[7]
    r, rt, dx, xt = vectors[0], vectors[1], vectors[2], vectors[3]
    if not shoot(x, plain(False), grid, rod_c, loads, work, Y, r, J):
        return STATUS_NOT_FINITE, 0, np.inf
    norm = _norm_inf(r)
    iterations = 0
    slow = 0
    exact = False  # whether Jinv is the exact inverse Jacobian at x
    for _ in range(3 * max_iterations):
        if norm <= tolerance:
            return STATUS_OK, iterations, norm
        if iterations >= max_iterations:
            break
        if have_jacobian[0] == 0:
            if not shoot(x, plain(True), grid, rod_c, loads, work, Y, r, J):
                return STATUS_NOT_FINITE, iterations, np.inf
            if _inverse3(J, Jinv) == 0.0:
                return STATUS_SINGULAR, iterations, norm
            have_jacobian[0] = 1
            exact = True
        fresh = exact
        # far from convergence the next iteration will need the Jacobian at the trial point:
        # integrate the variational equations along with the trial (one pass instead of two)
        var_trial = fresh and norm > FULL_TRIAL_RESIDUAL * tolerance
        for a in range(3):
            dx[a] = -(Jinv[a, 0] * r[0] + Jinv[a, 1] * r[1] + Jinv[a, 2] * r[2])
        big = np.sqrt(dx[0] ** 2 + dx[1] ** 2 + dx[2] ** 2)
        alpha = 1.0 if big <= max_step else max_step / big
        iterations += 1
        accepted = False
        phi = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
        for _ in range(1 if not fresh else LINE_SEARCH_HALVINGS + 1):
            for a in range(3):
                xt[a] = x[a] + alpha * dx[a]
            ok = shoot(xt, var_trial, grid, rod_c, loads, work, Y, rt, J)
            trial = _norm_inf(rt) if ok else np.inf
            if fresh:
                good = ok and rt[0] ** 2 + rt[1] ** 2 + rt[2] ** 2 <= (1.0 - 1e-4 * alpha) * phi
            else:
                good = trial <= CHORD_CONTRACTION * norm
            if good or trial <= tolerance:
                accepted = True
                break
            alpha *= 0.5
        if accepted and fresh and trial > 0.9 * norm:
            slow += 1
            if slow >= 3:  # creeping along a fold of the shooting map: continue the load
                return STATUS_LINE_SEARCH, iterations, norm
        if accepted:
            if var_trial and _inverse3(J, Jinv) != 0.0:
                exact = True  # J was integrated at the new point
            else:
                _broyden(Jinv, alpha, dx, r, rt)
                exact = False
                if fresh and alpha < 1.0:
                    have_jacobian[0] = 0  # far from the solution: no chord steps yet
            x[:] = xt
            r[:] = rt
            norm = trial
        elif fresh:
            # no descent along the Newton direction: the shooting map folds between here and
            # the solution; load continuation gets there in smaller steps
            return STATUS_LINE_SEARCH, iterations, norm
        else:
            have_jacobian[0] = 0  # the chord did not contract: a fresh Jacobian at x
            exact = False
            iterations -= 1  # (one plain pass, not counted as a Newton iteration)
    if norm <= tolerance:
        return STATUS_OK, iterations, norm
    return STATUS_MAX_ITER, iterations, norm


@njit(cache=True, inline="always")
def continuation(
    x, cbasis, p_from, p_to, grid, rod_c, loads, work, Y, Jinv, have_jacobian, controls, lengths
):
    """Follow the clamp moment ``x`` (in equilibrium at ``p_from``) to ``p_to`` in halved load
    steps on failure. Returns ``(status, iterations, residual, load_steps)``."""
    tolerance, max_iterations, max_step, min_load_step = controls
    lam = 0.0
    dlam = 1.0
    total = 0
    steps = 0
    saved = x.copy()
    residual = np.inf
    status = STATUS_OK
    p = p_from.copy()
    while lam < 1.0:
        target = next_target(lam, dlam)
        for q in range(p.shape[0]):
            p[q] = p_from[q] + target * (p_to[q] - p_from[q])
        combine_loads(cbasis, p, lengths, loads)
        saved[:] = x
        status, used, residual = newton(
            x,
            grid,
            rod_c,
            loads,
            work,
            Y,
            Jinv,
            have_jacobian,
            tolerance,
            max_iterations,
            max_step,
        )
        total += used
        ok = status == STATUS_OK
        lam, dlam, steps = next_load_step(ok, used, max_iterations, lam, target, dlam, steps)
        if not ok:
            x[:] = saved
            have_jacobian[0] = 0
            if dlam < min_load_step:
                return status, total, residual, steps
    return STATUS_OK, total, residual, steps


@njit(cache=True, inline="always")
def conjugate_pass(grid, rod_c, loads, Y):
    """The conjugate-point test of the solution whose step states are ``Y``.

    With dead loads the second variation of the energy is a quadratic form in the rotation
    field ``dtheta`` alone, and its Jacobi equations are the variational equations of the
    shooting pass in ``(dtheta, dm)``. A clamped-free rod is stable when every piece
    ``[sigma, L]`` of it, clamped at ``sigma`` and free at the tip, is (Manning, SIAM Review 51
    (2009) 193-212; Dhanakoti, arXiv 2407.07601): a short piece at the tip is, and stability is
    lost at the first ``sigma`` where that piece has a Jacobi field with ``dtheta(sigma) = 0``
    and a free tip -- a conjugate point. With ``T(sigma)`` the ``dtheta`` of the three fields
    started at the tip with ``dtheta(L) = I``, ``dm(L) = 0``, the conjugate points are the
    zeros of ``det T``; each simple one adds an unstable mode (the Morse index theorem:
    ``B^-1`` is positive definite) and changes the sign of ``det T``.

    The three fields are integrated from the tip to the clamp over the solution's own RK4
    steps, backwards, the state at each step's start reset to the forward solution's node
    state, so the test has the solver's fourth order; the state and fields are kept in
    registers (tuples), as in the plain pass.

    Returns ``(crossings, margin, largest_change)``: the sign changes of ``det T`` over the
    step nodes (a double conjugate point, of a rod with two equal bending stiffnesses, touches
    zero without one), the least ``det T`` (1 unloaded, 0 at a critical load, where a conjugate
    point reaches the clamp) and the largest change of an entry of ``T`` from one node to the
    next, relative to the largest entry at either node or 1 (in tension the fields grow like
    ``cosh``; the nodes resolve ``T`` when this is well below 1); -1 crossings when a value is
    not finite.
    """
    ta = (1.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    tb = (0.0, 1.0, 0.0, 0.0, 0.0, 0.0)
    tc = (0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    crossings = 0
    last_sign = 1.0
    margin = 1.0
    largest_change = 0.0
    for j in range(grid[0].shape[0] - 1, -1, -1):
        h, c, n0, nh, n1 = _step(j, grid, rod_c, loads)
        g = -h
        y = _row(Y, j + 1)
        k1, a1, b1, c1 = _fields_rhs(y, n1, c, ta, tb, tc)
        k2, a2, b2, c2 = _fields_rhs(
            _axpy15(y, 0.5 * g, k1), nh, c,
            _axpy6(ta, 0.5 * g, a1), _axpy6(tb, 0.5 * g, b1), _axpy6(tc, 0.5 * g, c1),
        )  # fmt: skip
        k3, a3, b3, c3 = _fields_rhs(
            _axpy15(y, 0.5 * g, k2), nh, c,
            _axpy6(ta, 0.5 * g, a2), _axpy6(tb, 0.5 * g, b2), _axpy6(tc, 0.5 * g, c2),
        )  # fmt: skip
        _, a4, b4, c4 = _fields_rhs(
            _axpy15(y, g, k3), n0, c, _axpy6(ta, g, a3), _axpy6(tb, g, b3), _axpy6(tc, g, c3)
        )
        sixth = g / 6.0
        na = _rk4_6(ta, sixth, a1, a2, a3, a4)
        nb = _rk4_6(tb, sixth, b1, b2, b3, b4)
        nc = _rk4_6(tc, sixth, c1, c2, c3, c4)
        change = 0.0
        size = 1.0
        for a in range(3):
            change = max(change, abs(na[a] - ta[a]), abs(nb[a] - tb[a]), abs(nc[a] - tc[a]))
            size = max(size, abs(ta[a]), abs(tb[a]), abs(tc[a]))
            size = max(size, abs(na[a]), abs(nb[a]), abs(nc[a]))
        ta, tb, tc = na, nb, nc
        largest_change = max(largest_change, change / size)
        # det T with the columns dtheta of the three fields
        d = (
            ta[0] * (tb[1] * tc[2] - tc[1] * tb[2])
            - tb[0] * (ta[1] * tc[2] - tc[1] * ta[2])
            + tc[0] * (ta[1] * tb[2] - tb[1] * ta[2])
        )
        if not np.isfinite(d):
            return -1, np.nan, np.nan
        if d != 0.0:
            sign = 1.0 if d > 0.0 else -1.0
            if sign != last_sign:
                crossings += 1
                last_sign = sign
        margin = min(margin, d)
    return crossings, margin, largest_change


@njit(cache=True, inline="always")
def certified(crossings, margin, change) -> bool:
    """Whether :func:`conjugate_pass`'s ``(crossings, margin, largest_change)`` certify the state
    stable by themselves (:data:`CONJUGATE_MARGIN`, :data:`CONJUGATE_RESOLUTION`); else the
    discrete tangent decides."""
    return crossings == 0 and margin >= CONJUGATE_MARGIN and change <= CONJUGATE_RESOLUTION


@njit(cache=True)
def conjugate_test(grid, rod_c, loads, Y):
    """:func:`conjugate_pass` called from Python (:meth:`rodsim.shooting.ShootingSolver.
    conjugate_points`); the path walk inlines the pass itself."""
    return conjugate_pass(grid, rod_c, loads, Y)


@njit(cache=True, inline="always")
def _hermite_weights(t, h):
    """Cubic Hermite weights of ``y0, f0, y1, f1`` at the fraction ``t`` of a step ``h``."""
    t2 = t * t
    t3 = t2 * t
    return 2.0 * t3 - 3.0 * t2 + 1.0, (t3 - 2.0 * t2 + t) * h, -2.0 * t3 + 3.0 * t2, (t3 - t2) * h


@njit(cache=True, inline="always")
def _hermite(w, y0, y1, f0, f1, a):
    """Cubic Hermite interpolant of component ``a`` with the weights ``w``."""
    return w[0] * y0[a] + w[1] * f0[a] + w[2] * y1[a] + w[3] * f1[a]


@njit(cache=True)
def dense_output(grid, rod_c, loads, Y, node_s, mid_s, positions, directors):
    """Positions at the node arclengths ``node_s`` and directors (rows, ``Q = R^T``) at the
    element midpoints ``mid_s`` from the step states ``Y``, by cubic Hermite interpolation
    (derivatives from the ODE at both ends of each step, in that step's module)."""
    starts, sizes, module, module_end = grid
    _, _, binv, kinv = rod_c
    S = starts.shape[0]
    inode = 0
    imid = 0
    nn = node_s.shape[0]
    nmid = mid_s.shape[0]
    f1 = _row(Y, 0)
    for j in range(S):
        k = module[j]
        s = starts[j]
        h = sizes[j]
        end = s + h if j < S - 1 else np.inf
        c = _module_constants(loads, binv, kinv, k)
        y0 = _row(Y, j)
        y1 = _row(Y, j + 1)
        if j == 0 or module[j - 1] != k:
            f0 = _rhs15(y0, _force(s, k, loads, module_end), c)
        else:
            f0 = f1  # the same state and module: the derivative at the step's start
        f1 = _rhs15(y1, _force(s + h, k, loads, module_end), c)
        while inode < nn and node_s[inode] <= end:
            w = _hermite_weights(min(max((node_s[inode] - s) / h, 0.0), 1.0), h)
            for a in range(3):
                positions[inode, a] = _hermite(w, y0, y1, f0, f1, a)
            inode += 1
        while imid < nmid and mid_s[imid] <= end:
            w = _hermite_weights(min(max((mid_s[imid] - s) / h, 0.0), 1.0), h)
            a00, a01, a02 = (
                _hermite(w, y0, y1, f0, f1, 3),
                _hermite(w, y0, y1, f0, f1, 4),
                _hermite(w, y0, y1, f0, f1, 5),
            )
            a10, a11, a12 = (
                _hermite(w, y0, y1, f0, f1, 6),
                _hermite(w, y0, y1, f0, f1, 7),
                _hermite(w, y0, y1, f0, f1, 8),
            )
            a20, a21, a22 = (
                _hermite(w, y0, y1, f0, f1, 9),
                _hermite(w, y0, y1, f0, f1, 10),
                _hermite(w, y0, y1, f0, f1, 11),
            )
            # one polar (Newton-Schulz) step onto SO(3), R <- R C with C = (3 I - R^T R) / 2:
            # the interpolant is orthogonal to O(h^4), so one step leaves O(h^8)
            c00 = 1.5 - 0.5 * (a00 * a00 + a10 * a10 + a20 * a20)
            c11 = 1.5 - 0.5 * (a01 * a01 + a11 * a11 + a21 * a21)
            c22 = 1.5 - 0.5 * (a02 * a02 + a12 * a12 + a22 * a22)
            c01 = -0.5 * (a00 * a01 + a10 * a11 + a20 * a21)
            c02 = -0.5 * (a00 * a02 + a10 * a12 + a20 * a22)
            c12 = -0.5 * (a01 * a02 + a11 * a12 + a21 * a22)
            # directors are the rows of Q = (R C)^T
            D = directors[imid]
            D[0, 0] = a00 * c00 + a01 * c01 + a02 * c02
            D[1, 0] = a00 * c01 + a01 * c11 + a02 * c12
            D[2, 0] = a00 * c02 + a01 * c12 + a02 * c22
            D[0, 1] = a10 * c00 + a11 * c01 + a12 * c02
            D[1, 1] = a10 * c01 + a11 * c11 + a12 * c12
            D[2, 1] = a10 * c02 + a11 * c12 + a12 * c22
            D[0, 2] = a20 * c00 + a21 * c01 + a22 * c02
            D[1, 2] = a20 * c01 + a21 * c11 + a22 * c12
            D[2, 2] = a20 * c02 + a21 * c12 + a22 * c22
            imid += 1


@njit(cache=True, inline="always")
def tip_output(grid, rod_c, loads, Y, node_s, out):
    """The tip position (the last node of ``node_s``) into ``out`` as :func:`dense_output`
    computes it, with the same arithmetic (bit for bit), without the rest of the shape."""
    starts, sizes, module, module_end = grid
    _, _, binv, kinv = rod_c
    j = starts.shape[0] - 1
    k = module[j]
    s = starts[j]
    h = sizes[j]
    c = _module_constants(loads, binv, kinv, k)
    y0 = _row(Y, j)
    y1 = _row(Y, j + 1)
    # dense_output carries the derivative at a step's start over from the step before
    at = s if j == 0 or module[j - 1] != k else starts[j - 1] + sizes[j - 1]
    f0 = _rhs15(y0, _force(at, k, loads, module_end), c)
    f1 = _rhs15(y1, _force(s + h, k, loads, module_end), c)
    w = _hermite_weights(min(max((node_s[node_s.shape[0] - 1] - s) / h, 0.0), 1.0), h)
    for a in range(3):
        out[a] = _hermite(w, y0, y1, f0, f1, a)


@njit(cache=True, inline="always")
def initial_moment(rod_c, grid, loads, x):
    """Clamp moment of the loads on the straight rod (moment balance of the whole rod with
    the reference shape): ``M + (p(L) - p0) x F + int (p(s) - p0) x f ds``; a cold start for
    Newton (rest curvature needs no clamp moment: an unloaded actuated rod has m = 0)."""
    starts, sizes, module, module_end = grid
    base_position, R0, binv, kinv = rod_c
    F, M, f = loads[0], loads[1], loads[2]
    L = module_end[module_end.shape[0] - 1]
    d3 = R0[:, 2]
    for a in range(3):
        x[a] = M[a]
    cross = np.empty(3)
    cross[0] = d3[1] * F[2] - d3[2] * F[1]
    cross[1] = d3[2] * F[0] - d3[0] * F[2]
    cross[2] = d3[0] * F[1] - d3[1] * F[0]
    x += L * cross
    s = 0.0
    for k in range(module_end.shape[0]):
        length = module_end[k] - s
        arm = 0.5 * (module_end[k] + s) * length  # int s ds over the module
        cross[0] = d3[1] * f[k, 2] - d3[2] * f[k, 1]
        cross[1] = d3[2] * f[k, 0] - d3[0] * f[k, 2]
        cross[2] = d3[0] * f[k, 1] - d3[1] * f[k, 0]
        x += arm * cross
        s = module_end[k]


@njit(cache=True, inline="always")
def _det3(a) -> float:
    return (
        a[0, 0] * (a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1])
        - a[0, 1] * (a[1, 0] * a[2, 2] - a[1, 2] * a[2, 0])
        + a[0, 2] * (a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0])
    )


@njit(cache=True)
def refresh_mode(mode):
    """The last lowest mode plus a tenth of a fixed mixture of all modes: the warm start of
    inverse iteration. Without the mixture a mode kept orthogonal to the new lowest one by a
    symmetry (torsion of a straight column, when compression makes bending the lowest) stays
    in its own subspace and inverse iteration stops at the wrong eigenvalue."""
    size = np.sqrt((mode * mode).sum())
    if not np.isfinite(size) or size == 0.0:
        size = 1.0
        mode[:] = 0.0
    nb = mode.shape[0]
    mix = 0.0
    for r in range(nb):
        for a in range(3):
            mix += (1.0 + 0.1 * np.sin(3.0 * r + a)) ** 2
    mix = np.sqrt(mix)
    for r in range(nb):
        for a in range(3):
            mode[r, a] += 0.1 * size / mix * (1.0 + 0.1 * np.sin(3.0 * r + a))


@njit(cache=True)
def buffers(modules: int, steps: int):
    """Work arrays of one shooting solve: the loads at a case (as :func:`combine_loads` fills
    them), the RK4 stages of a pass with the variational equations and the states at the
    step nodes."""
    loads = (
        np.zeros(3),
        np.zeros(3),
        np.zeros((modules, 3)),
        np.zeros((modules, 3)),
        np.zeros((modules, 3)),
        np.zeros((modules, 3)),
    )
    work = (
        np.zeros(FULL),
        np.zeros(FULL),
        np.zeros(FULL),
        np.zeros(FULL),
        np.zeros(FULL),
        np.zeros(FULL),
        np.zeros((4, 3)),  # Newton's residual, trial residual, step and trial point
        np.zeros((3, 3)),  # the Jacobian of a pass with the variational equations
    )
    return loads, work, np.zeros((steps + 1, BASE))


@njit(cache=True)
def solve_cases(
    cbasis,
    grid,
    rod_c,
    lengths,
    x_start,
    p_start,
    shape_start,
    params,
    controls,
    node_s,
    mid_s,
    check,
    conjugate,
    shapes,
    rod_data,
    basis,
    weights,
    scale,
):
    """The compiled path walk: each case warm-started from the last (quadratic or secant
    prediction of the clamp moment when the cases lie on a line, else the last clamp moment
    plus the moment of the load change on the last shape, ``shape_start`` at ``p_start``),
    load continuation where Newton fails.

    With ``check`` each state's stability is tested: with ``conjugate`` by its conjugate points
    (:func:`conjugate_pass`), the discrete tangent at the reconstructed state deciding where
    that test is not conclusive (:data:`CONJUGATE_MARGIN`, :data:`CONJUGATE_RESOLUTION`); else
    by the tangent alone.

    With ``shapes`` every case's positions and directors are returned; else only its tip (as
    positions (m, 1, 3); directors (m, 0, 3, 3)), the shape computed only where it is needed (the
    tangent's test, a predictor off the line of the last cases, and the last case before the
    walk stopped, returned as ``last_shape``: positions and directors, NaN when it stopped at
    its first case).

    Returns per case positions, directors, status, iterations, residual, load steps, unstable
    modes, the tangent's lowest eigenvalue (-1 / NaN without ``check``; NaN where the
    conjugate-point test decided), the test that decided (:class:`rodsim.StabilityTest`) and
    the conjugate-point margin (NaN where it did not run), the clamp moments ``x`` (m, 3) and
    ``last_shape``. Stops (``stopped`` is its index,
    else m) at the first case that is unstable, failed, needed load continuation (Newton did
    not converge from the prediction; the first case may continue the load from ``p_start``)
    or where the sign of the shooting Jacobian's determinant changed (a singular point was
    crossed): the caller has the discrete solver take that case and resumes from it.
    """
    tolerance, max_iterations, max_step, min_load_step = controls
    m = params.shape[0]
    n = mid_s.shape[0]
    nb = weights.shape[0]
    S = grid[0].shape[0]
    nm = lengths.shape[0]
    positions = np.full((m, n + 1 if shapes else 1, 3), np.nan)
    directors = np.full((m, n if shapes else 0, 3, 3), np.nan)
    # the shape of the case at hand where ``shapes`` is off, and the last case's step states
    # and loads, from which its shape is computed when it is needed after all
    here_positions = np.full((n + 1, 3), np.nan)
    here_directors = np.full((n, 3, 3), np.nan)
    last_shape = (np.full((n + 1, 3), np.nan), np.full((n, 3, 3), np.nan))
    status = np.zeros(m, dtype=np.int32)
    iterations = np.zeros(m, dtype=np.int32)
    residual = np.full(m, np.inf)
    load_steps = np.zeros(m, dtype=np.int32)
    unstable = np.zeros(m, dtype=np.int32)
    lowest = np.full(m, np.nan)
    tested = np.zeros(m, dtype=np.int8)
    conjugate_margin = np.full(m, np.nan)
    clamp = np.full((m, 3), np.nan)
    loads, work, Y = buffers(nm, S)
    last_loads, _, last_Y = buffers(nm, S)
    Jinv = np.zeros((3, 3))
    have_jacobian = np.zeros(1, dtype=np.int64)
    mode = np.empty((nb, 3))
    for r in range(nb):
        for a in range(3):
            mode[r, a] = 1.0 + 0.1 * np.sin(3.0 * r + a)
    fresh = jacobian_store(nb)
    x = x_start.copy()
    shape = shape_start.copy()
    x_prev = x_start.copy()
    x_pp = x_start.copy()
    p_pp = p_start.copy()
    have_pp = False
    trial = np.empty(3)
    p_here = p_start.copy()
    p_prev = p_start.copy()
    have_prev = False
    stopped = m
    last_sign = 0
    for c in range(m):
        t = secant_ratio(p_prev, p_here, params[c]) if have_prev else 0.0
        t0 = secant_ratio(p_pp, p_prev, p_here) if have_pp and t > 0.0 else 0.0
        if not shapes and c > 0:
            # the last case's step states and loads are kept by swapping the buffers: this
            # case's pass writes its own from scratch
            Y, last_Y = last_Y, Y
            loads, last_loads = last_loads, loads
            if t == 0.0:  # the predictor below needs the last case's shape
                dense_output(grid, rod_c, last_loads, last_Y, node_s, mid_s, shape,
                             here_directors)
        combine_loads(cbasis, params[c], lengths, loads)
        st = STATUS_MAX_ITER
        it = 0
        res = np.inf
        steps = 0
        if t0 > 0.0:
            # quadratic through the last three cases on the line (coordinates -1 - 1/t0, -1, 0)
            tp = -1.0 - 1.0 / t0
            w_here = (t + 1.0) * (t - tp) / (1.0 * (0.0 - tp))
            w_prev = t * (t - tp) / ((-1.0) * (-1.0 - tp))
            w_pp = t * (t + 1.0) / (tp * (tp + 1.0))
            for a in range(3):
                trial[a] = w_here * x[a] + w_prev * x_prev[a] + w_pp * x_pp[a]
        elif t > 0.0:
            for a in range(3):
                trial[a] = x[a] + t * (x[a] - x_prev[a])
        else:
            _predict(x, shape, node_s, loads, cbasis, p_here, lengths, trial)
        st, it, res = newton(
            trial,
            grid,
            rod_c,
            loads,
            work,
            Y,
            Jinv,
            have_jacobian,
            tolerance,
            max_iterations,
            max_step,
        )
        steps = 1
        if st != STATUS_OK and c > 0:
            # Newton did not converge from the prediction: a fold or another branch may lie in
            # between, where shooting could jump unnoticed; the discrete solver takes the case
            stopped = c
            break
        if st != STATUS_OK:
            trial[:] = x
            have_jacobian[0] = 0
            st, it2, res, steps = continuation(
                trial,
                cbasis,
                p_here,
                params[c],
                grid,
                rod_c,
                loads,
                work,
                Y,
                Jinv,
                have_jacobian,
                controls,
                lengths,
            )
            it += it2
        status[c], iterations[c], residual[c], load_steps[c] = st, it, res, steps
        if st != STATUS_OK:
            stopped = c
            break
        # the sign of det dm(L)/dm(0) changes where the tangent is singular (the continuum
        # Jacobi test: a conjugate point at the tip): a critical point was crossed
        # (Jinv: Newton's last inverse Jacobian, Broyden-updated; 0 when none was needed yet)
        sign = 0
        if have_jacobian[0] == 1:
            sign = 1 if _det3(Jinv) > 0.0 else -1
        if sign * last_sign < 0:
            stopped = c
            break
        if sign != 0:
            last_sign = sign
        x_pp[:] = x_prev
        p_pp[:] = p_prev
        have_pp = have_prev
        x_prev[:] = x
        x[:] = trial
        p_prev[:] = p_here
        p_here[:] = params[c]
        have_prev = True
        clamp[c] = x
        if shapes:
            dense_output(grid, rod_c, loads, Y, node_s, mid_s, positions[c], directors[c])
            shape[:] = positions[c]
            case_directors = directors[c]
        else:
            tip_output(grid, rod_c, loads, Y, node_s, positions[c, 0])
            case_directors = here_directors
        if not check:
            unstable[c] = -1
            continue
        tested[c] = TEST_TANGENT
        if conjugate:
            crossings, margin, change = conjugate_pass(grid, rod_c, loads, Y)
            conjugate_margin[c] = margin
            if certified(crossings, margin, change):
                tested[c] = TEST_CONJUGATE
                continue
            tested[c] = TEST_FALLBACK
        if not shapes:
            dense_output(grid, rod_c, loads, Y, node_s, mid_s, here_positions, here_directors)
        refresh_mode(mode)
        load_data = loads_at(params[c], basis)
        negative, value = stability(
            rod_data, load_data, case_directors, weights, mode, plain(True), fresh, scale
        )
        unstable[c] = negative
        lowest[c] = value
        if negative > 0:
            stopped = c
            break
    if not shapes and 0 < stopped < m:
        dense_output(grid, rod_c, last_loads, last_Y, node_s, mid_s, last_shape[0], last_shape[1])
    return (
        positions,
        directors,
        status,
        iterations,
        residual,
        load_steps,
        unstable,
        lowest,
        tested,
        conjugate_margin,
        clamp,
        last_shape,
        stopped,
    )


@njit(cache=True)
def moment_from_positions(positions, node_s, loads, lengths, x):
    """Clamp moment of a known shape (node positions at ``node_s``) by the moment balance of
    the whole rod: ``M + (p(L) - p0) x F + int (p - p0) x f ds`` (trapezoidal in ``s``)."""
    F, M, f = loads[0], loads[1], loads[2]
    nn = positions.shape[0]
    for a in range(3):
        x[a] = M[a]
    arm = np.empty(3)
    for a in range(3):
        arm[a] = positions[nn - 1, a] - positions[0, a]
    x[0] += arm[1] * F[2] - arm[2] * F[1]
    x[1] += arm[2] * F[0] - arm[0] * F[2]
    x[2] += arm[0] * F[1] - arm[1] * F[0]
    k = 0
    end = lengths[0]
    for i in range(nn - 1):
        mid = 0.5 * (node_s[i] + node_s[i + 1])
        while mid > end and k < lengths.shape[0] - 1:
            k += 1
            end += lengths[k]
        ds = node_s[i + 1] - node_s[i]
        for a in range(3):
            arm[a] = 0.5 * (positions[i, a] + positions[i + 1, a]) - positions[0, a]
        x[0] += ds * (arm[1] * f[k, 2] - arm[2] * f[k, 1])
        x[1] += ds * (arm[2] * f[k, 0] - arm[0] * f[k, 2])
        x[2] += ds * (arm[0] * f[k, 1] - arm[1] * f[k, 0])


def pack(cbasis, grid, rod_c, lengths, node_s, mid_s, tolerance_data, max_iterations):
    """The static data of :func:`solve_one` as one float and one int array (a compiled call
    then unboxes two arrays instead of some twenty)."""
    floats = np.concatenate(
        [
            np.ravel(a)
            for a in (
                *cbasis,
                grid[0],
                grid[1],
                grid[3],
                *rod_c,
                lengths,
                node_s,
                mid_s,
                tolerance_data,
            )
        ]
    )
    P, nm = cbasis[2].shape[:2]
    ints = np.concatenate(
        [[P, nm, grid[0].shape[0], mid_s.shape[0], max_iterations], grid[2]]
    ).astype(np.int64)
    return np.ascontiguousarray(floats), ints


@njit(cache=True, inline="always")
def _take(F, at, size):
    """The ``size`` values of ``F`` from ``at`` on, and the offset after them (inlined: its
    constant sizes would otherwise compile it once per literal value)."""
    return F[at : at + size], at + size


@njit(cache=True, inline="always")
def unpack(F, ints):
    """The tuples of :func:`pack` back, as views."""
    P, nm, S, n, max_iterations = ints[0], ints[1], ints[2], ints[3], ints[4]
    module = ints[5 : 5 + S]
    at = 0
    tip_force, at = _take(F, at, 3 * P)
    tip_moment, at = _take(F, at, 3 * P)
    force, at = _take(F, at, 3 * P * nm)
    kappa0, at = _take(F, at, 3 * P * nm)
    sigma0, at = _take(F, at, 3 * P * nm)
    starts, at = _take(F, at, S)
    sizes, at = _take(F, at, S)
    module_end, at = _take(F, at, nm)
    base_position, at = _take(F, at, 3)
    R0, at = _take(F, at, 9)
    binv, at = _take(F, at, 3 * nm)
    kinv, at = _take(F, at, 3 * nm)
    lengths, at = _take(F, at, nm)
    node_s, at = _take(F, at, n + 1)
    mid_s, at = _take(F, at, n)
    tol, at = _take(F, at, 4 + P)
    cbasis = (
        tip_force.reshape((P, 3)),
        tip_moment.reshape((P, 3)),
        force.reshape((P, nm, 3)),
        kappa0.reshape((P, nm, 3)),
        sigma0.reshape((P, nm, 3)),
    )
    grid = (starts, sizes, module, module_end)
    rod_c = (base_position, R0.reshape((3, 3)), binv.reshape((nm, 3)), kinv.reshape((nm, 3)))
    return cbasis, grid, rod_c, lengths, node_s, mid_s, tol, max_iterations


@njit(cache=True)
def _predict(x, positions, node_s, loads, cbasis, p_old, lengths, out):
    """``x`` plus the change of the loads' moment about the clamp from ``p_old`` to the
    loads in ``loads``, both on the shape ``positions``: a predictor that is exact while the
    shape does not change."""
    nm = lengths.shape[0]
    old = (
        np.empty(3),
        np.empty(3),
        np.empty((nm, 3)),
        np.empty((nm, 3)),
        np.empty((nm, 3)),
        np.empty((nm, 3)),
    )
    combine_loads(cbasis, p_old, lengths, old)
    new_moment = np.empty(3)
    old_moment = np.empty(3)
    moment_from_positions(positions, node_s, loads, lengths, new_moment)
    moment_from_positions(positions, node_s, old, lengths, old_moment)
    for a in range(3):
        out[a] = x[a] + new_moment[a] - old_moment[a]


@njit(cache=True)
def solve_one(F, ints, params, state, have_jacobian, positions, directors):
    """One case at ``params`` into the preallocated ``positions``, ``directors``.

    ``F, ints`` from :func:`pack`; ``state = (x (3), Jinv (9), warm, last params (P))``: when
    ``warm``, Newton starts from the clamp moment ``x`` of the last case (whose shape
    ``positions`` still holds) plus the moment of the load change on that shape; else from the
    moment balance of the straight rod; load continuation from the unloaded rod where that
    fails. ``state`` is updated on success. Returns ``(status, iterations, residual,
    load_steps)``."""
    cbasis, grid, rod_c, lengths, node_s, mid_s, tol, max_iterations = unpack(F, ints)
    P = params.shape[0]
    # tol = (relative tolerance, torque base, max_step, min_load_step, per-part scales (P))
    scale = tol[1]
    for q in range(P):
        scale += abs(params[q]) * tol[4 + q]
    tolerance = tol[0] * scale
    controls = (tolerance, max_iterations, tol[2], tol[3])
    nm = lengths.shape[0]
    S = grid[0].shape[0]
    loads, work, Y = buffers(nm, S)
    Jinv = state[3:12].reshape((3, 3))
    combine_loads(cbasis, params, lengths, loads)
    trial = np.empty(3)
    if state[12] != 0.0:
        # the last clamp moment, corrected by the moment of the load change on the last shape
        _predict(state[:3], positions, node_s, loads, cbasis, state[13:], lengths, trial)
    else:
        have_jacobian[0] = 0
        initial_moment(rod_c, grid, loads, trial)
    st, it, res = newton(
        trial, grid, rod_c, loads, work, Y, Jinv, have_jacobian, tolerance, max_iterations, tol[2]
    )
    steps = 1
    if st != STATUS_OK:
        # from the straight, unloaded rod (clamp moment zero, no base load either)
        trial[:] = 0.0
        have_jacobian[0] = 0
        st, it2, res, steps = continuation(
            trial,
            cbasis,
            np.zeros_like(params),
            params,
            grid,
            rod_c,
            loads,
            work,
            Y,
            Jinv,
            have_jacobian,
            controls,
            lengths,
        )
        it += it2
    if st == STATUS_OK:
        state[:3] = trial
        state[12] = 1.0
        state[13:] = params
        dense_output(grid, rod_c, loads, Y, node_s, mid_s, positions, directors)
    return st, it, res, steps
