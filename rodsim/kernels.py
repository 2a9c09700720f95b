"""Compiled kernels of the discrete static Cosserat rod (Gazzola et al. 2018 discretisation).

State and conventions
---------------------
A rod has ``n`` elements and ``n + 1`` nodes. ``Q[i]`` holds the directors of element ``i`` as
rows (``Q[i] @ v`` gives the material components of a lab vector ``v``). Node 0 is clamped, the
tip node ``n`` is free. Curvature lives on joints: joint ``j >= 1`` joins elements ``j-1`` and
``j``. The clamp is either PyElastica's (element 0 held fixed, first-order accurate at the clamp)
or a half-element joint 0 between the clamp frame and a free element 0, which makes the
discretisation second-order accurate (a uniform curvature gives the exact arc).

Dead loads only (tip force, tip moment, gravity, distributed force, chamber actuation as rest
strains) make the static problem reducible: the force balance at the nodes gives every
element's internal force in closed form, ``N_i = sum of the external node forces beyond i``,
and the constitutive law then gives each element's stretch vector ``w_i = Q_i (x_{i+1} - x_i)
/ l_i`` from ``Q_i`` alone. What remains is the torque balance of the free elements in the
rotations alone, whose Jacobian is block tridiagonal (each torque couples an element to its two
neighbours), solved here by a block Thomas sweep. No time stepping is involved.

Two constitutive laws share this structure:

- ``linear`` (the study's Eqs. 7-8): ``n = K (v - d3 - sigma0)``, ``m = B (u - kappa0)``;
- ``pyelastica`` (PyElastica 1.0's discrete equations): the internal force is divided by the
  element dilatation ``e`` and the couple by the cube of the Voronoi dilatation ``epsilon``.

The torque on element ``i`` (material frame) is, as in PyElastica's ``_compute_internal_torques``
with all velocities zero::

    T_i = Δ(m)_i + A(kappa x m D)_i + (w_i x Q_i N_i) l_i + tau_ext_i

with ``Δ`` the difference and ``A`` the trapezoidal average of joint quantities (zero ghosts).

Compile cost
------------
numba compiles every kernel on its own and then again inside each kernel that calls it (the
callee's LLVM code is linked into the caller's, optimised and translated once more), so each
level of a call tree compiles everything below it anew. A kernel called from one place only is
therefore inlined there (``inline="always"``: it is compiled once, as part of its caller), in
this module and in :mod:`rodsim.stability`, :mod:`rodsim.path` and
:mod:`rodsim._shooting_kernels`; so are a few tiny kernels that would otherwise compile once
per literal argument. Kernels called from several places or from Python stay on their own.
Each kernel compiles for one signature: callers pass the same dtypes and layouts, and bools
through :func:`plain`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rodsim.status import Status

# Forward-difference step for Jacobian columns, rad. sqrt(machine eps) balances truncation
# (~h) against round-off (~eps/h): the Jacobian is then good to ~1e-8 relative, which keeps
# Newton's contraction far below the tolerances used.
FD_STEP = 1.0e-8
#: Largest last Newton step, rad, after which its Jacobian still stands for the solution's.
REUSE_STEP = 1.0e-5

# numba reads module globals as compile-time constants: plain ints named after rodsim.Status
STATUS_OK = int(Status.CONVERGED)
STATUS_MAX_ITER = int(Status.MAX_ITERATIONS)
STATUS_LINE_SEARCH = int(Status.LINE_SEARCH)
STATUS_SINGULAR = int(Status.SINGULAR)
STATUS_NO_STRETCH = int(Status.NO_STRETCH)  # pyelastica law: no dilatation balances the tension
STATUS_NOT_FINITE = int(Status.NOT_FINITE)


@njit(cache=True, inline="always")
def plain(flag: bool) -> bool:
    """``flag`` as an ordinary bool. Compiled code types a constant argument as a literal, and
    numba compiles the called kernel once more for each literal value (seconds for the large
    kernels); a comparison's result is never a literal."""
    return flag != False  # noqa: E712


@njit(cache=True)
def rotation_matrix(v: np.ndarray, out: np.ndarray) -> None:
    """Rodrigues: ``out = exp([v]x)`` for the rotation vector ``v`` (rad)."""
    theta = np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if theta < 1e-300:
        k0 = k1 = k2 = s = c = 0.0
    else:
        k0, k1, k2 = v[0] / theta, v[1] / theta, v[2] / theta
        s, c = np.sin(theta), 1.0 - np.cos(theta)
    out[0, 0] = 1.0 - c * (k1 * k1 + k2 * k2)
    out[1, 1] = 1.0 - c * (k0 * k0 + k2 * k2)
    out[2, 2] = 1.0 - c * (k0 * k0 + k1 * k1)
    out[0, 1] = -s * k2 + c * k0 * k1
    out[1, 0] = s * k2 + c * k0 * k1
    out[0, 2] = s * k1 + c * k0 * k2
    out[2, 0] = -s * k1 + c * k0 * k2
    out[1, 2] = -s * k0 + c * k1 * k2
    out[2, 1] = s * k0 + c * k1 * k2


@njit(cache=True)
def relative_rotation_vector(qa: np.ndarray, qb: np.ndarray, out: np.ndarray) -> None:
    """PyElastica's ``_inv_rotate`` of one pair: ``-log(qb qa^T)``, rad, into ``out``."""
    # entries of r = qb qa^T, written out: 3x3 products through BLAS cost more than the math
    s0 = s1 = s2 = trace = 0.0
    for k in range(3):
        s0 += qb[2, k] * qa[1, k] - qb[1, k] * qa[2, k]
        s1 += qb[0, k] * qa[2, k] - qb[2, k] * qa[0, k]
        s2 += qb[1, k] * qa[0, k] - qb[0, k] * qa[1, k]
        trace += qb[0, k] * qa[0, k] + qb[1, k] * qa[1, k] + qb[2, k] * qa[2, k]
    sin_theta = 0.5 * np.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
    theta = np.arctan2(sin_theta, 0.5 * (trace - 1.0))
    # theta / (2 sin theta), evaluated without cancellation near theta = 0
    f = 0.5 * theta / sin_theta if sin_theta > 1e-6 else 0.5 * (1.0 + theta * theta / 6.0)
    out[0] = -f * s0
    out[1] = -f * s1
    out[2] = -f * s2


@njit(cache=True)
def _mm(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]


@njit(cache=True)
def _matvec(q: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    for a in range(3):
        out[a] = q[a, 0] * v[0] + q[a, 1] * v[1] + q[a, 2] * v[2]


@njit(cache=True)
def internal_forces(node_forces: np.ndarray) -> np.ndarray:
    """Element internal forces (lab, N) of a clamped-free rod under dead node forces.

    ``N_i`` is the sum of the external forces on nodes ``i+1 .. n``: the discrete force balance
    of every free node, solved from the tip inwards.
    """
    n = node_forces.shape[0] - 1
    out = np.zeros((n, 3))
    acc = np.zeros(3)
    for i in range(n - 1, -1, -1):
        acc += node_forces[i + 1]
        out[i] = acc
    return out


@njit(cache=True)
def stretch_vectors(
    Q: np.ndarray,
    N: np.ndarray,
    shear_stretch: np.ndarray,
    sigma0: np.ndarray,
    pyelastica: bool,
    w: np.ndarray,
) -> bool:
    """Fill ``w[i] = Q_i (x_{i+1} - x_i) / l_i`` from the constitutive law; False if impossible.

    ``linear``:  ``K (w - e3 - sigma0) = Q N``.
    ``pyelastica``: ``K (w - e3 - sigma0) = |w| Q N``: with ``c = e3 + sigma0`` and
    ``b = K^-1 Q N``, ``w = c + e b`` where the dilatation ``e = |w|`` is the positive root of
    ``e^2 (1 - b.b) - 2 e (c.b) - c.c = 0``.
    """
    n = Q.shape[0]
    qn = np.empty(3)
    for i in range(n):
        _matvec(Q[i], N[i], qn)
        b0 = qn[0] / shear_stretch[i, 0]
        b1 = qn[1] / shear_stretch[i, 1]
        b2 = qn[2] / shear_stretch[i, 2]
        c0, c1, c2 = sigma0[i, 0], sigma0[i, 1], 1.0 + sigma0[i, 2]
        if not pyelastica:
            w[i, 0], w[i, 1], w[i, 2] = c0 + b0, c1 + b1, c2 + b2
            continue
        bb = b0 * b0 + b1 * b1 + b2 * b2
        cb = c0 * b0 + c1 * b1 + c2 * b2
        cc = c0 * c0 + c1 * c1 + c2 * c2
        a = 1.0 - bb
        disc = cb * cb + a * cc
        if a <= 0.0 or disc < 0.0:
            return False
        root = np.sqrt(disc)
        # the two algebraically equal forms, each free of cancellation on its side of cb = 0
        e = (cb + root) / a if cb >= 0.0 else cc / (root - cb)
        w[i, 0], w[i, 1], w[i, 2] = c0 + e * b0, c1 + e * b1, c2 + e * b2
    return True


@njit(cache=True)
def torque_residual(rod_data, load_data, Q: np.ndarray, w: np.ndarray, out: np.ndarray) -> bool:
    """Torque balance (material frame, N m) of the free elements into ``out``.

    ``rod_data = (rest_lengths (n,), shear_stretch (n, 3), bend_twist (n, 3), joint_lengths
    (n,), base_frame (3, 3), clamp_joint, pyelastica)``. Joint ``j >= 1`` joins elements
    ``j-1`` and ``j``; joint 0 joins the clamp frame to element 0 over half an element and
    exists only when ``clamp_joint`` (then element 0 is free; otherwise it is clamped, as in
    PyElastica). ``load_data = (kappa0 (n, 3) per joint, sigma0 (n, 3), N (n, 3) internal
    forces, tip_moment (3,))``. ``out`` has one row per free element. Returns False when the
    stretch law has no solution.
    """
    rest_lengths, shear_stretch, bend_twist, joint_lengths, base_frame, clamp_joint, pyel = rod_data
    kappa0, sigma0, N, tip_moment = load_data
    n = Q.shape[0]
    if not stretch_vectors(Q, N, shear_stretch, sigma0, pyel, w):
        return False
    first = 0 if clamp_joint else 1
    qn = np.empty(3)
    # shear couple and tip moment first, then each joint's couple to its two elements
    for i in range(first, n):
        _matvec(Q[i], N[i], qn)
        r = i - first
        length = rest_lengths[i]
        out[r, 0] = (w[i, 1] * qn[2] - w[i, 2] * qn[1]) * length
        out[r, 1] = (w[i, 2] * qn[0] - w[i, 0] * qn[2]) * length
        out[r, 2] = (w[i, 0] * qn[1] - w[i, 1] * qn[0]) * length
    _matvec(Q[n - 1], tip_moment, qn)
    for a in range(3):
        out[n - 1 - first, a] += qn[a]
    kappa = np.empty(3)
    for j in range(first, n):
        length = joint_lengths[j]
        relative_rotation_vector(base_frame if j == 0 else Q[j - 1], Q[j], kappa)
        k0, k1, k2 = kappa[0] / length, kappa[1] / length, kappa[2] / length
        scale = 1.0
        if pyel:
            e_a = np.sqrt(w[j - 1, 0] ** 2 + w[j - 1, 1] ** 2 + w[j - 1, 2] ** 2)
            e_b = np.sqrt(w[j, 0] ** 2 + w[j, 1] ** 2 + w[j, 2] ** 2)
            dil = (e_a * rest_lengths[j - 1] + e_b * rest_lengths[j]) / (2.0 * length)
            scale = 1.0 / (dil * dil * dil)
        m0 = bend_twist[j, 0] * (k0 - kappa0[j, 0]) * scale
        m1 = bend_twist[j, 1] * (k1 - kappa0[j, 1]) * scale
        m2 = bend_twist[j, 2] * (k2 - kappa0[j, 2]) * scale
        h = 0.5 * length
        c0 = (k1 * m2 - k2 * m1) * h
        c1 = (k2 * m0 - k0 * m2) * h
        c2 = (k0 * m1 - k1 * m0) * h
        r = j - first  # the element distal to joint j
        out[r, 0] += c0 - m0
        out[r, 1] += c1 - m1
        out[r, 2] += c2 - m2
        if r > 0:
            out[r - 1, 0] += c0 + m0
            out[r - 1, 1] += c1 + m1
            out[r - 1, 2] += c2 + m2
    return True


@njit(cache=True)
def node_positions(Q: np.ndarray, w: np.ndarray, rest_lengths: np.ndarray, base: np.ndarray):
    """Node positions (lab, m): ``x_{i+1} = x_i + l_i Q_i^T w_i`` from directors and stretches."""
    n = Q.shape[0]
    x = np.empty((n + 1, 3))
    x[0] = base
    for i in range(n):
        for a in range(3):
            step = Q[i, 0, a] * w[i, 0] + Q[i, 1, a] * w[i, 1] + Q[i, 2, a] * w[i, 2]
            x[i + 1, a] = x[i, a] + rest_lengths[i] * step
    return x


@njit(cache=True)
def rotate_elements(Q: np.ndarray, delta: np.ndarray, out: np.ndarray) -> None:
    """``out[i] = exp(-[delta_r]) Q[i]`` for the free elements (the last ``len(delta)``).

    Each free element turns about its own material axis ``delta_r`` (rad); a clamped first
    element is copied unchanged.
    """
    first = Q.shape[0] - delta.shape[0]
    out[:first] = Q[:first]
    neg = np.zeros(3)
    rot = np.empty((3, 3))
    for i in range(first, Q.shape[0]):
        r = i - first
        neg[0], neg[1], neg[2] = -delta[r, 0], -delta[r, 1], -delta[r, 2]
        rotation_matrix(neg, rot)
        _mm(rot, Q[i], out[i])


@njit(cache=True)
def jacobian_blocks(rod_data, load_data, Q: np.ndarray, residual: np.ndarray):
    """Block-tridiagonal Jacobian of :func:`torque_residual` in the free element rotations.

    Returns ``(lower, diag, upper)``, each (nb, 3, 3): row block ``r`` against column blocks
    ``r-1``, ``r``, ``r+1``. Column ``k`` of every block with column index ``c = colour
    (mod 3)`` comes from one residual with all those elements perturbed at once (three colours
    x three axes = nine residuals), since a torque only sees its two neighbours.
    """
    n = Q.shape[0]
    nb = residual.shape[0]
    lower = np.zeros((nb, 3, 3))
    diag = np.zeros((nb, 3, 3))
    upper = np.zeros((nb, 3, 3))
    delta = np.zeros((nb, 3))
    Qp = np.empty_like(Q)
    w = np.empty((n, 3))
    rp = np.empty((nb, 3))
    for colour in range(3):
        for k in range(3):
            delta[:, :] = 0.0
            for c in range(colour, nb, 3):
                delta[c, k] = FD_STEP
            rotate_elements(Q, delta, Qp)
            torque_residual(rod_data, load_data, Qp, w, rp)
            for c in range(colour, nb, 3):
                for a in range(3):
                    diag[c, a, k] = (rp[c, a] - residual[c, a]) / FD_STEP
                    if c > 0:
                        upper[c - 1, a, k] = (rp[c - 1, a] - residual[c - 1, a]) / FD_STEP
                    if c < nb - 1:
                        lower[c + 1, a, k] = (rp[c + 1, a] - residual[c + 1, a]) / FD_STEP
    return lower, diag, upper


@njit(cache=True)
def _skew(v: np.ndarray, out: np.ndarray) -> None:
    """``out = [v]x``, the matrix of ``u -> v x u``."""
    out[0, 0] = out[1, 1] = out[2, 2] = 0.0
    out[0, 1], out[0, 2] = -v[2], v[1]
    out[1, 0], out[1, 2] = v[2], -v[0]
    out[2, 0], out[2, 1] = -v[1], v[0]


@njit(cache=True)
def _log_derivative(v: np.ndarray, sign: float, k: np.ndarray, out: np.ndarray) -> None:
    """``I + sign [v]x / 2 + beta [v]x^2``: the inverse SO(3) Jacobian at the rotation -v.

    With ``v = -log(qb qa^T)`` and elements turned as in :func:`rotate_elements`,
    ``dv/d(delta_b)`` is this with ``sign = +1`` and ``dv/d(delta_a)`` minus this with
    ``sign = -1``.
    """
    theta2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    theta = np.sqrt(theta2)
    if theta < 1e-4:
        beta = 1.0 / 12.0 + theta2 / 720.0
    else:
        beta = 1.0 / theta2 - (1.0 + np.cos(theta)) / (2.0 * theta * np.sin(theta))
    _skew(v, k)
    _mm(k, k, out)
    for i in range(3):
        for j in range(3):
            out[i, j] = beta * out[i, j] + 0.5 * sign * k[i, j]
        out[i, i] += 1.0


@njit(cache=True)
def jacobian_linear(rod_data, load_data, Q: np.ndarray, w: np.ndarray, nb: int):
    """Exact block-tridiagonal Jacobian of :func:`torque_residual` for the ``linear`` law.

    ``w`` holds the stretch vectors of ``Q`` (as left by :func:`torque_residual`). Same layout
    as :func:`jacobian_blocks`. Per joint, with ``G = dv/d(delta) / D``: ``dm = B G`` and
    ``d(kappa x m D / 2) = D/2 ([kappa]x B - [m]x) G``; per element, the shear couple
    ``l (w x q)`` with ``q = Q N`` and ``w = e3 + sigma0 + K^-1 q`` changes by
    ``l ([w]x [q]x - [q]x K^-1 [q]x) delta``; the tip moment ``tau = Q M`` by ``[tau]x delta``.
    """
    rest_lengths, shear_stretch, bend_twist, joint_lengths, base_frame, clamp_joint, _ = rod_data
    kappa0, _, N, tip_moment = load_data
    n = Q.shape[0]
    first = 0 if clamp_joint else 1
    lower = np.zeros((nb, 3, 3))
    diag = np.zeros((nb, 3, 3))
    upper = np.zeros((nb, 3, 3))
    q = np.empty(3)
    sq = np.empty((3, 3))
    sw = np.empty((3, 3))
    t1 = np.empty((3, 3))
    t2 = np.empty((3, 3))
    for i in range(first, n):
        _matvec(Q[i], N[i], q)
        _skew(q, sq)
        _skew(w[i], sw)
        _mm(sw, sq, t1)
        for a in range(3):
            for b in range(3):
                t2[a, b] = sq[a, b] / shear_stretch[i, a]
        _mm(sq, t2, sw)
        r = i - first
        for a in range(3):
            for b in range(3):
                diag[r, a, b] += rest_lengths[i] * (t1[a, b] - sw[a, b])
    _matvec(Q[n - 1], tip_moment, q)
    _skew(q, sq)
    for a in range(3):
        for b in range(3):
            diag[nb - 1, a, b] += sq[a, b]
    v = np.empty(3)
    kappa = np.empty(3)
    m = np.empty(3)
    skm = np.empty((3, 3))
    h = np.empty((3, 3))
    g = np.empty((3, 3))
    dc = np.empty((3, 3))
    for j in range(first, n):
        length = joint_lengths[j]
        relative_rotation_vector(base_frame if j == 0 else Q[j - 1], Q[j], v)
        for a in range(3):
            kappa[a] = v[a] / length
            m[a] = bend_twist[j, a] * (kappa[a] - kappa0[j, a])
        # H = D/2 ([kappa]x B - [m]x)
        _skew(kappa, sq)
        _skew(m, skm)
        for a in range(3):
            for b in range(3):
                h[a, b] = 0.5 * length * (sq[a, b] * bend_twist[j, b] - skm[a, b])
        rb = j - first  # distal element of the joint
        ra = rb - 1  # proximal element (-1: the clamp frame, or clamped element 0)
        for side in range(2):
            col = rb if side == 0 else ra
            if col < 0:
                continue
            _log_derivative(v, 1.0 if side == 0 else -1.0, t1, g)
            sign = 1.0 if side == 0 else -1.0
            for a in range(3):
                for b in range(3):
                    g[a, b] *= sign / length
            _mm(h, g, dc)
            # rows: distal element gets dc - dm, proximal element dc + dm (dm = B G)
            for a in range(3):
                for b in range(3):
                    dm = bend_twist[j, a] * g[a, b]
                    if side == 0:
                        diag[rb, a, b] += dc[a, b] - dm
                        if ra >= 0:
                            upper[ra, a, b] += dc[a, b] + dm
                    else:
                        lower[rb, a, b] += dc[a, b] - dm
                        diag[ra, a, b] += dc[a, b] + dm
    return lower, diag, upper


@njit(cache=True)
def _inverse3(a: np.ndarray, out: np.ndarray) -> float:
    """Inverse of a 3x3 matrix by cofactors into ``out``; returns the determinant."""
    c00 = a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1]
    c01 = a[1, 2] * a[2, 0] - a[1, 0] * a[2, 2]
    c02 = a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]
    det = a[0, 0] * c00 + a[0, 1] * c01 + a[0, 2] * c02
    if det == 0.0 or not np.isfinite(det):
        return 0.0
    inv = 1.0 / det
    out[0, 0] = c00 * inv
    out[1, 0] = c01 * inv
    out[2, 0] = c02 * inv
    out[0, 1] = (a[0, 2] * a[2, 1] - a[0, 1] * a[2, 2]) * inv
    out[1, 1] = (a[0, 0] * a[2, 2] - a[0, 2] * a[2, 0]) * inv
    out[2, 1] = (a[0, 1] * a[2, 0] - a[0, 0] * a[2, 1]) * inv
    out[0, 2] = (a[0, 1] * a[1, 2] - a[0, 2] * a[1, 1]) * inv
    out[1, 2] = (a[0, 2] * a[1, 0] - a[0, 0] * a[1, 2]) * inv
    out[2, 2] = (a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]) * inv
    return det


@njit(cache=True, inline="always")
def solve_block_tridiagonal(lower, diag, upper, rhs, out) -> bool:
    """Block Thomas algorithm for ``J x = rhs`` with 3x3 blocks; False if a pivot block is singular.

    Without pivoting across blocks: fine for the tangent of a stable rod equilibrium, which is
    close to symmetric positive definite; at a singular point (a fold) it reports failure.
    """
    nb = diag.shape[0]
    dinv = np.empty((nb, 3, 3))
    y = np.empty((nb, 3))
    d = np.empty((3, 3))
    g = np.empty((3, 3))
    gu = np.empty((3, 3))
    tmp = np.empty(3)
    scale = np.abs(diag).max() + 1e-300
    tiny = 1e-14 * scale**3
    if abs(_inverse3(diag[0], dinv[0])) < tiny:
        return False
    y[0] = rhs[0]
    for r in range(1, nb):
        _mm(lower[r], dinv[r - 1], g)
        _mm(g, upper[r - 1], gu)
        for a in range(3):
            for b in range(3):
                d[a, b] = diag[r, a, b] - gu[a, b]
        if abs(_inverse3(d, dinv[r])) < tiny:
            return False
        _matvec(g, y[r - 1], tmp)
        for a in range(3):
            y[r, a] = rhs[r, a] - tmp[a]
    _matvec(dinv[nb - 1], y[nb - 1], out[nb - 1])
    for r in range(nb - 2, -1, -1):
        _matvec(upper[r], out[r + 1], tmp)
        for a in range(3):
            tmp[a] = y[r, a] - tmp[a]
        _matvec(dinv[r], tmp, out[r])
    return True


@njit(cache=True)
def _combine_flat(flat: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``sum_k p_k flat[k]`` of loads flattened to (P, size)."""
    out = np.zeros(flat.shape[1])
    for k in range(p.shape[0]):
        if p[k] != 0.0:
            for i in range(flat.shape[1]):
                out[i] += p[k] * flat[k, i]
    return out


@njit(cache=True, inline="always")
def _combine(basis: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Loads at parameters ``p``: ``sum_k p_k basis[k]`` (loads are affine in the parameters).
    Inlined, so that the loop compiles once (:func:`_combine_flat`) for loads of any shape."""
    return _combine_flat(basis.reshape((basis.shape[0], -1)), p).reshape(basis.shape[1:])


@njit(cache=True)
def _max_abs(a: np.ndarray) -> float:
    return np.abs(a).max() if a.size > 0 else 0.0


@njit(cache=True)
def jacobian_store(nb: int):
    """Room for the last Jacobian of :func:`newton`: ``(lower, diag, upper, valid)``."""
    return (
        np.zeros((nb, 3, 3)),
        np.zeros((nb, 3, 3)),
        np.zeros((nb, 3, 3)),
        np.zeros(1, dtype=np.int64),
    )


@njit(cache=True)
def newton(rod_data, load_data, Q, tolerance, max_iterations, max_rotation_step, keep):
    """Damped Newton on the torque balance; updates ``Q`` in place.

    Returns ``(status, iterations, residual)`` with ``residual`` the max-norm of the torque
    balance (N m). Each step is capped at ``max_rotation_step`` rad per element (so a step
    cannot jump to another winding of the rod) and backtracked until ``|T|^2`` decreases.
    The last Jacobian is copied into ``keep`` (see :func:`jacobian_store`) when the step taken
    from it was at most :data:`REUSE_STEP` rad (``valid`` 1; else 0): at convergence it is
    then the solution's tangent to that relative accuracy, and the stability check reuses it.
    """
    keep[3][0] = 0
    n = Q.shape[0]
    nb = n - (0 if rod_data[5] else 1)
    w = np.empty((n, 3))
    res = np.empty((nb, 3))
    trial_res = np.empty((nb, 3))
    step = np.empty((nb, 3))
    trial = np.empty_like(Q)
    if not torque_residual(rod_data, load_data, Q, w, res):
        return STATUS_NO_STRETCH, 0, np.inf
    norm = _max_abs(res)
    phi = (res * res).sum()
    for it in range(max_iterations + 1):
        if not np.isfinite(phi):
            return STATUS_NOT_FINITE, it, np.inf
        if norm <= tolerance:
            return STATUS_OK, it, norm
        if it == max_iterations:
            break
        if rod_data[6]:
            lower, diag, upper = jacobian_blocks(rod_data, load_data, Q, res)
        else:
            lower, diag, upper = jacobian_linear(rod_data, load_data, Q, w, nb)
        if not solve_block_tridiagonal(lower, diag, upper, -res, step):
            return STATUS_SINGULAR, it, norm
        biggest = 0.0
        for r in range(nb):
            biggest = max(biggest, np.sqrt(step[r, 0] ** 2 + step[r, 1] ** 2 + step[r, 2] ** 2))
        # a tangent taken this close to the solution is the solution's to ~REUSE_STEP relative
        keep[3][0] = 0
        if biggest <= REUSE_STEP:
            keep[0][:] = lower
            keep[1][:] = diag
            keep[2][:] = upper
            keep[3][0] = 1
        alpha = 1.0 if biggest <= max_rotation_step else max_rotation_step / biggest
        accepted = False
        for _ in range(30):
            rotate_elements(Q, alpha * step, trial)
            if torque_residual(rod_data, load_data, trial, w, trial_res):
                trial_phi = (trial_res * trial_res).sum()
                if trial_phi <= (1.0 - 1e-4 * alpha) * phi or _max_abs(trial_res) <= tolerance:
                    accepted = True
                    break
            alpha *= 0.5
        if not accepted:
            return STATUS_LINE_SEARCH, it + 1, norm
        Q[:] = trial
        res[:] = trial_res
        phi = (res * res).sum()
        norm = _max_abs(res)
    return STATUS_MAX_ITER, max_iterations, norm


@njit(cache=True)
def loads_at(p, basis):
    """``(kappa0, sigma0, N, tip_moment)`` at load parameters ``p`` from the load ``basis``
    ``(node_forces (P, n+1, 3), tip_moment (P, 3), kappa0 (P, n, 3), sigma0 (P, n, 3))``."""
    forces, moment, kappa0, sigma0 = basis
    return (
        _combine(kappa0, p),
        _combine(sigma0, p),
        internal_forces(_combine(forces, p)),
        _combine(moment, p),
    )


@njit(cache=True, inline="always")
def next_load_step(converged, iterations, max_iterations, lam, target, dlam, steps):
    """The load-step policy of both path solvers: after an accepted step at ``target`` the
    fraction moves there and an easy step (at most a third of ``max_iterations``) doubles the
    next one; after a failed step it is halved. Returns ``(lam, dlam, steps)``. Inlined: a
    caller's ``steps = 0`` would otherwise compile it once more for the literal 0."""
    if converged:
        return target, dlam * 2.0 if iterations <= max_iterations // 3 else dlam, steps + 1
    return lam, dlam * 0.5, steps


@njit(cache=True, inline="always")
def next_target(lam, dlam):
    """The load fraction the next step tries: ``lam + dlam``, or the end when that is within
    round-off of it (inlined, like :func:`next_load_step`: a few operations)."""
    target = lam + dlam
    return 1.0 if target > 1.0 - 1e-12 else target


@njit(cache=True, inline="always")
def continuation(rod_data, basis, Q, p_from, p_to, settings, keep):
    """Follow the equilibrium from load parameters ``p_from`` (where ``Q`` is in equilibrium)
    to ``p_to``, trying the whole way first and halving the load step on failure.

    ``settings = (tolerance, max_iterations, max_rotation_step, min_load_step)``. Returns
    ``(status, newton_iterations, residual, load_steps, reached)``; on failure the status tells
    why, ``Q`` holds the last equilibrium reached on the way and ``reached`` its fraction of
    the way.
    """
    tolerance, max_iterations, max_rotation_step, min_load_step = settings
    lam = 0.0
    dlam = 1.0
    total_iterations = 0
    steps = 0
    saved = Q.copy()
    residual = 0.0
    while lam < 1.0:
        target = next_target(lam, dlam)
        load_data = loads_at(p_from + target * (p_to - p_from), basis)
        saved[:] = Q
        status, iterations, residual = newton(
            rod_data, load_data, Q, tolerance, max_iterations, max_rotation_step, keep
        )
        total_iterations += iterations
        ok = status == STATUS_OK
        lam, dlam, steps = next_load_step(ok, iterations, max_iterations, lam, target, dlam, steps)
        if not ok:
            Q[:] = saved
            if dlam < min_load_step:
                return status, total_iterations, residual, steps, lam
    return STATUS_OK, total_iterations, residual, steps, 1.0
