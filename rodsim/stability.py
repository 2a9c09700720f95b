"""Stability of a discrete rod equilibrium, and the way from an unstable one to a stable one.

With dead loads and chamber actuation as rest strains the torque balance is the gradient of an
energy in the element rotations (the positions are eliminated exactly, and for fixed rotations
the stretch/shear energy is convex), so the tangent stiffness ``K = -dT/d(delta)`` of the
reduced system is symmetric at an equilibrium and its inertia is that of the whole rod with
all six strain modes. The discrete torque balance is that energy's gradient only to second
order in the joint rotations (PyElastica's couple), so its tangent is symmetric only to O(h^2)
in a twisted 3D state (2e-4 relative on the default module at 20 elements; exactly in a
plane): its symmetric part is used, whose lowest eigenvalue is the full tangent's to the
square of that asymmetry (``tests/rodsim/test_sensitivity.py``).

- **Inertia for free.** ``K`` is block tridiagonal; its block LDL^T factorisation ``K = L D L^T``
  is a congruence, so (Sylvester) the number of negative eigenvalues of ``K`` is the number of
  negative eigenvalues of the 3x3 pivots ``D_r``.
- **Margin.** The lowest eigenvalue of ``K v = lambda M v`` with ``M = diag(l_i)`` (the element
  lengths: the discrete L2 product of rotation fields), scaled by ``L^2 / EI``, to ~1e-6
  relative (inverse iteration; a block iteration when the low modes cluster). This is
  independent of the number of elements and comparable across robots: an unloaded cantilever
  has ``pi^2 / 4`` in bending (``pi^2 GJ / (4 EI)`` in torsion), and an axial compression P
  lowers the bending value by ``P L^2 / EI``, so the margin is the dimensionless load that
  would still have to be added to buckle. Found by inverse iteration on the same factors,
  warm-started from the last mode; a dense eigensolver only for states already unstable.
- **Settling.** From an unstable equilibrium (or past a fold) the stable state is the end of
  the gradient flow ``M d(delta)/dt = T``; it is followed with pseudo-transient continuation
  (backward Euler with a pseudo-time step ``1 / mu``: ``(J - mu M) step = -T``), starting with
  a small push along the unstable mode, and polished by Newton.

Kernels called from one place are inlined there (see "Compile cost" in :mod:`rodsim.kernels`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rodsim.kernels import (
    STATUS_MAX_ITER,
    STATUS_NO_STRETCH,
    STATUS_NOT_FINITE,
    STATUS_OK,
    _inverse3,
    jacobian_blocks,
    jacobian_linear,
    node_positions,
    rotate_elements,
    stretch_vectors,
    torque_residual,
)

#: Relative eigen-residual at which inverse iteration stops: the eigenvalue is then good to
#: about its square over the relative gap to the next one (~1e-6 relative).
EIGEN_RTOL = 1e-3
#: Inverse iterations at most before a block iteration takes over (low modes in a cluster).
MAX_EIGEN_ITERATIONS = 30
#: Vectors of the block iteration that takes over when the low modes cluster.
BLOCK = 4
#: Relative margin below an eigenvalue found at which the inertia must show no eigenvalue:
#: certifies it is the lowest (to this much).
CERTIFY = 1e-5
#: Largest element rotation of the push along an unstable mode, rad.
PUSH = 0.05
#: Eigenvalues above ``-NEUTRAL * EI / L^2`` count as stable: a neutral mode (zero up to the
#: tangent's round-off, ~1e-7 here) comes from a symmetry, e.g. a buckled column of round
#: section may turn about its axis at no cost.
NEUTRAL = 1e-5


@njit(cache=True)
def _sym3_eigenvalues(a: np.ndarray) -> tuple[float, float, float]:
    """Eigenvalues of a symmetric 3x3 matrix, ascending (trigonometric closed form)."""
    p1 = a[0, 1] ** 2 + a[0, 2] ** 2 + a[1, 2] ** 2
    q = (a[0, 0] + a[1, 1] + a[2, 2]) / 3.0
    if p1 == 0.0:
        # the diagonal, ordered by three compare-and-swaps (a compiled sorted() of a list is a
        # whole timsort, compiled again in every kernel above this one)
        lo, mid, hi = a[0, 0], a[1, 1], a[2, 2]
        if lo > mid:
            lo, mid = mid, lo
        if mid > hi:
            mid, hi = hi, mid
        if lo > mid:
            lo, mid = mid, lo
        return lo, mid, hi
    p2 = (a[0, 0] - q) ** 2 + (a[1, 1] - q) ** 2 + (a[2, 2] - q) ** 2 + 2.0 * p1
    p = np.sqrt(p2 / 6.0)
    b = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            b[i, j] = (a[i, j] - (q if i == j else 0.0)) / p
    r = 0.5 * (
        b[0, 0] * (b[1, 1] * b[2, 2] - b[1, 2] * b[2, 1])
        - b[0, 1] * (b[1, 0] * b[2, 2] - b[1, 2] * b[2, 0])
        + b[0, 2] * (b[1, 0] * b[2, 1] - b[1, 1] * b[2, 0])
    )
    r = min(max(r, -1.0), 1.0)
    phi = np.arccos(r) / 3.0
    high = q + 2.0 * p * np.cos(phi)
    low = q + 2.0 * p * np.cos(phi + 2.0 * np.pi / 3.0)
    return low, 3.0 * q - high - low, high


@njit(cache=True)
def _negative_eigenvalues3(a: np.ndarray) -> int:
    """Negative eigenvalues of a non-singular symmetric 3x3 matrix: the negative pivots of its
    LDL^T (Sylvester), with the eigenvalues instead when a leading minor vanishes."""
    d0 = a[0, 0]
    minor = a[0, 0] * a[1, 1] - a[0, 1] * a[0, 1]
    scale = np.abs(a).max()
    if abs(d0) <= 1e-12 * scale or abs(minor) <= 1e-12 * scale * scale:
        e0, e1, e2 = _sym3_eigenvalues(a)
        return int(e0 < 0.0) + int(e1 < 0.0) + int(e2 < 0.0)
    det = (
        a[0, 0] * (a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1])
        - a[0, 1] * (a[1, 0] * a[2, 2] - a[1, 2] * a[2, 0])
        + a[0, 2] * (a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0])
    )
    d1 = minor / d0
    d2 = det / minor
    return int(d0 < 0.0) + int(d1 < 0.0) + int(d2 < 0.0)


@njit(cache=True)
def symmetric_tangent(lower, diag, upper):
    """``K = -(J + J^T) / 2`` of a block-tridiagonal Jacobian: its diagonal blocks and the
    blocks below the diagonal (``sub[r]`` couples rotation ``r`` to ``r - 1``)."""
    nb = diag.shape[0]
    kd = np.empty((nb, 3, 3))
    ks = np.zeros((nb, 3, 3))
    for r in range(nb):
        for a in range(3):
            for b in range(3):
                kd[r, a, b] = -0.5 * (diag[r, a, b] + diag[r, b, a])
                if r > 0:
                    ks[r, a, b] = -0.5 * (lower[r, a, b] + upper[r - 1, b, a])
    return kd, ks


@njit(cache=True)
def factor(kd, ks, weights, shift, pivot_inverse) -> int:
    """Block LDL^T of ``K - shift M`` (``M = diag(weights)`` per block); returns the number of
    negative eigenvalues (Sylvester), or -1 if a pivot is singular. Stores the pivot inverses
    for :func:`solve_factored`."""
    nb = kd.shape[0]
    pivot = np.empty((3, 3))
    g = np.empty((3, 3))
    negative = 0
    for r in range(nb):
        for a in range(3):
            for b in range(3):
                pivot[a, b] = kd[r, a, b]
            pivot[a, a] -= shift * weights[r]
        if r > 0:
            # pivot -= S_r P_{r-1}^-1 S_r^T
            for a in range(3):
                for b in range(3):
                    acc = 0.0
                    for c in range(3):
                        acc += ks[r, a, c] * pivot_inverse[r - 1, c, b]
                    g[a, b] = acc
            for a in range(3):
                for b in range(3):
                    acc = 0.0
                    for c in range(3):
                        acc += g[a, c] * ks[r, b, c]
                    pivot[a, b] -= acc
        for a in range(3):
            for b in range(a + 1, 3):
                mean = 0.5 * (pivot[a, b] + pivot[b, a])
                pivot[a, b] = mean
                pivot[b, a] = mean
        scale = np.abs(pivot).max()
        if abs(_inverse3(pivot, pivot_inverse[r])) <= 1e-15 * scale**3:
            return -1
        negative += _negative_eigenvalues3(pivot)
    return negative


@njit(cache=True)
def solve_factored(ks, pivot_inverse, rhs, out) -> None:
    """Solve ``(K - shift M) x = rhs`` with the factors of :func:`factor`."""
    nb = rhs.shape[0]
    z = rhs.copy()
    tmp = np.empty(3)
    for r in range(1, nb):
        for a in range(3):
            tmp[a] = 0.0
            for b in range(3):
                tmp[a] += pivot_inverse[r - 1, a, b] * z[r - 1, b]
        for a in range(3):
            for b in range(3):
                z[r, a] -= ks[r, a, b] * tmp[b]
    for r in range(nb - 1, -1, -1):
        for a in range(3):
            tmp[a] = z[r, a]
            if r < nb - 1:
                for b in range(3):
                    tmp[a] -= ks[r + 1, b, a] * out[r + 1, b]
        for a in range(3):
            acc = 0.0
            for b in range(3):
                acc += pivot_inverse[r, a, b] * tmp[b]
            out[r, a] = acc


@njit(cache=True)
def _apply(kd, ks, x, out) -> None:
    """``out = K x`` for the block-tridiagonal symmetric ``K``."""
    nb = x.shape[0]
    for r in range(nb):
        for a in range(3):
            acc = 0.0
            for b in range(3):
                acc += kd[r, a, b] * x[r, b]
                if r > 0:
                    acc += ks[r, a, b] * x[r - 1, b]
                if r < nb - 1:
                    acc += ks[r + 1, b, a] * x[r + 1, b]
            out[r, a] = acc


@njit(cache=True)
def _lowest_dense(kd, ks, weights, mode) -> float:
    """Lowest eigenpair of ``K v = lambda M v`` by a dense symmetric eigensolver."""
    nb = kd.shape[0]
    size = 3 * nb
    dense = np.zeros((size, size))
    for r in range(nb):
        for a in range(3):
            for b in range(3):
                scale = 1.0 / np.sqrt(weights[r] * weights[r])
                dense[3 * r + a, 3 * r + b] = kd[r, a, b] * scale
                if r > 0:
                    scale = 1.0 / np.sqrt(weights[r] * weights[r - 1])
                    dense[3 * r + a, 3 * (r - 1) + b] = ks[r, a, b] * scale
                    dense[3 * (r - 1) + b, 3 * r + a] = ks[r, a, b] * scale
    values, vectors = np.linalg.eigh(dense)
    for r in range(nb):
        for a in range(3):
            mode[r, a] = vectors[3 * r + a, 0] / np.sqrt(weights[r])
    return values[0]


@njit(cache=True, inline="always")
def lowest_mode(kd, ks, weights, negative, pivot_inverse, mode) -> float:
    """Lowest eigenvalue of ``K v = lambda M v`` [N m / (rad m)]; ``mode`` (nb, 3) holds a
    start vector on entry and the eigenvector on exit.

    A stable state (``negative == 0``, factors of ``K`` in ``pivot_inverse``): inverse
    iteration, whose Rayleigh quotient converges to the eigenvalue nearest zero, which is then
    the lowest. An unstable one: the dense eigensolver (rare, and the exact lowest is wanted).
    """
    if negative != 0:
        return _lowest_dense(kd, ks, weights, mode)
    nb = kd.shape[0]
    # the last mode, plus a little of everything: a warm start that is never exactly
    # orthogonal to the lowest mode (a symmetric state would otherwise keep it so for ever)
    x = mode.copy()
    size = np.sqrt((x * x).sum())
    for r in range(nb):
        for a in range(3):
            x[r, a] += 1e-3 * size * np.sin(7.0 * r + 3.0 * a + 1.0)
    y = np.empty((nb, 3))
    kx = np.empty((nb, 3))
    value = np.inf
    for iteration in range(MAX_EIGEN_ITERATIONS):
        norm = 0.0
        for r in range(nb):
            for a in range(3):
                norm += weights[r] * x[r, a] * x[r, a]
        norm = np.sqrt(norm)
        if not norm > 0.0 or not np.isfinite(norm):
            return _lowest_dense(kd, ks, weights, mode)
        for r in range(nb):
            for a in range(3):
                x[r, a] /= norm
                y[r, a] = weights[r] * x[r, a]
        _apply(kd, ks, x, kx)
        value = (x * kx).sum()  # the Rayleigh quotient, x being M-normalised
        # stop on the eigen-residual |K x - value M x|_(M^-1), not on a stalling quotient:
        # near-equal low modes make the quotient creep while x is still a mixture
        misfit = 0.0
        for r in range(nb):
            for a in range(3):
                misfit += (kx[r, a] - value * y[r, a]) ** 2 / weights[r]
        if iteration >= 1 and np.sqrt(misfit) <= EIGEN_RTOL * abs(value):
            # an eigenpair, but the lowest? Sylvester: K - s M has no negative eigenvalue for
            # s just below it only if none lies lower (a warm start that is itself a higher
            # eigenvector, e.g. torsion once a bending mode has crossed below it, passes the
            # residual test at once)
            if factor(kd, ks, weights, (1.0 - CERTIFY) * value, np.empty_like(pivot_inverse)) == 0:
                mode[:] = x
                return value
            break
        solve_factored(ks, pivot_inverse, y, x)
    # not found in that many steps, or not the lowest: the low modes lie close together (e.g.
    # bending about both axes and torsion of a round rod); a block of vectors separates them
    value = _lowest_block(kd, ks, weights, pivot_inverse, x, mode)
    if factor(kd, ks, weights, (1.0 - CERTIFY) * value, np.empty_like(pivot_inverse)) == 0:
        return value
    return _lowest_dense(kd, ks, weights, mode)


@njit(cache=True, inline="always")
def _lowest_block(kd, ks, weights, pivot_inverse, start, mode) -> float:
    """Lowest eigenpair by subspace iteration with a block of :data:`BLOCK` vectors and
    Rayleigh-Ritz: it converges at the ratio of the lowest to the (BLOCK+1)-th eigenvalue, so
    a cluster of up to BLOCK close modes does not slow it down."""
    # written in scalar loops, not array expressions (the same operations in the same order):
    # their temporaries and broadcasting would be compiled again in every kernel above this one
    nb = kd.shape[0]
    block = np.empty((BLOCK, nb, 3))
    for r in range(nb):
        for a in range(3):
            block[0, r, a] = start[r, a]
    for b in range(1, BLOCK):
        for r in range(nb):
            for a in range(3):
                block[b, r, a] = np.sin(5.0 * b * r + 11.0 * a + 3.0 * b)
    applied = np.empty((BLOCK, nb, 3))
    y = np.empty((nb, 3))
    ritz = np.empty((BLOCK, BLOCK))
    rotated = np.empty((BLOCK, nb, 3))
    kx = np.empty((nb, 3))
    value = np.inf
    for _ in range(MAX_EIGEN_ITERATIONS):
        # M-orthonormalise (modified Gram-Schmidt), then Rayleigh-Ritz on the span
        for b in range(BLOCK):
            for c in range(b):
                dot = 0.0
                for r in range(nb):
                    part = 0.0
                    for a in range(3):
                        part += block[b, r, a] * block[c, r, a]
                    dot += weights[r] * part
                for r in range(nb):
                    for a in range(3):
                        block[b, r, a] -= dot * block[c, r, a]
            norm = 0.0
            for r in range(nb):
                part = 0.0
                for a in range(3):
                    part += block[b, r, a] ** 2
                norm += weights[r] * part
            size = np.sqrt(norm)
            for r in range(nb):
                for a in range(3):
                    block[b, r, a] /= size
        for b in range(BLOCK):
            _apply(kd, ks, block[b], applied[b])
        for b in range(BLOCK):
            for c in range(BLOCK):
                one = 0.0
                other = 0.0
                for r in range(nb):
                    for a in range(3):
                        one += block[b, r, a] * applied[c, r, a]
                for r in range(nb):
                    for a in range(3):
                        other += block[c, r, a] * applied[b, r, a]
                ritz[b, c] = 0.5 * (one + other)
        values, vectors = np.linalg.eigh(ritz)
        for r in range(nb):
            for a in range(3):
                kx[r, a] = 0.0
                for b in range(BLOCK):
                    rotated[b, r, a] = 0.0
        for b in range(BLOCK):
            for c in range(BLOCK):
                for r in range(nb):
                    for a in range(3):
                        rotated[b, r, a] += vectors[c, b] * block[c, r, a]
                        if b == 0:
                            kx[r, a] += vectors[c, 0] * applied[c, r, a]
        for b in range(BLOCK):
            for r in range(nb):
                for a in range(3):
                    block[b, r, a] = rotated[b, r, a]
        value = values[0]
        misfit = 0.0
        for r in range(nb):
            for a in range(3):
                misfit += (kx[r, a] - value * weights[r] * block[0, r, a]) ** 2 / weights[r]
        if np.sqrt(misfit) <= EIGEN_RTOL * abs(value):
            break
        for b in range(BLOCK):
            for r in range(nb):
                for a in range(3):
                    y[r, a] = weights[r] * block[b, r, a]
            solve_factored(ks, pivot_inverse, y, block[b])
    for r in range(nb):
        for a in range(3):
            mode[r, a] = block[0, r, a]
    return value


@njit(cache=True, inline="always")
def tangent(rod_data, load_data, Q, keep):
    """The symmetric tangent ``(kd, ks)`` at the converged state ``Q``: from the Jacobian
    Newton left in ``keep`` (one step before ``Q``, within the Newton tolerance of it), else
    evaluated at ``Q``."""
    if keep[3][0] == 1:
        return symmetric_tangent(keep[0], keep[1], keep[2])
    n = Q.shape[0]
    nb = n - (0 if rod_data[5] else 1)
    w = np.empty((n, 3))
    res = np.empty((nb, 3))
    torque_residual(rod_data, load_data, Q, w, res)
    if rod_data[6]:
        lower, diag, upper = jacobian_blocks(rod_data, load_data, Q, res)
    else:
        lower, diag, upper = jacobian_linear(rod_data, load_data, Q, w, nb)
    return symmetric_tangent(lower, diag, upper)


@njit(cache=True)
def stability(rod_data, load_data, Q, weights, mode, need_margin, keep, scale):
    """``(unstable_modes, lowest_eigenvalue)`` of the equilibrium ``Q``; ``mode`` is updated
    to the lowest mode when the eigenvalue is computed (else NaN is returned for it). ``keep``
    may hold Newton's last Jacobian (see :func:`tangent`); ``scale`` is EI / L^2 (for
    :data:`NEUTRAL`)."""
    kd, ks = tangent(rod_data, load_data, Q, keep)
    pivot_inverse = np.empty((kd.shape[0], 3, 3))
    negative = factor(kd, ks, weights, -NEUTRAL * scale, pivot_inverse)
    if negative < 0:
        # exactly singular: a critical point; the dense solver gives the modes
        value = _lowest_dense(kd, ks, weights, mode)
        return 0 if value >= 0.0 else 1, value
    if not need_margin and negative == 0:
        return 0, np.nan
    return negative, lowest_mode(kd, ks, weights, negative, pivot_inverse, mode)


@njit(cache=True)
def _tip(rod_data, load_data, Q, base) -> np.ndarray:
    n = Q.shape[0]
    w = np.empty((n, 3))
    stretch_vectors(Q, load_data[2], rod_data[1], load_data[1], rod_data[6], w)
    return node_positions(Q, w, rod_data[0], base)[n]


@njit(cache=True, inline="always")
def push_direction(rod_data, load_data, Q, mode, base) -> None:
    """Scale ``mode`` to a push of :data:`PUSH` rad and fix its sign by a rule that does not
    depend on the path: the tip moves toward +y (out of the plane of the study's robot), else
    (no y motion) toward +x, else toward +z."""
    biggest = 0.0
    for r in range(mode.shape[0]):
        biggest = max(biggest, np.sqrt((mode[r] ** 2).sum()))
    if biggest == 0.0:
        return
    mode *= PUSH / biggest
    trial = np.empty_like(Q)
    rotate_elements(Q, mode, trial)
    move = _tip(rod_data, load_data, trial, base) - _tip(rod_data, load_data, Q, base)
    size = np.sqrt((move**2).sum())
    for a in (1, 0, 2):
        if abs(move[a]) > 1e-6 * size:
            if move[a] < 0.0:
                mode *= -1.0
            return


@njit(cache=True)
def settle(rod_data, load_data, Q, push, weights, mu, tolerance, max_iterations, max_step):
    """Follow the gradient flow from ``Q`` turned by ``push`` to an equilibrium.

    Pseudo-transient continuation: backward-Euler steps ``(K + mu M) step = T`` with the
    symmetric tangent ``K``. ``mu`` [N m / (rad m)] starts as given (a pseudo-time step
    ``1 / mu``: small enough to leave a saddle along its unstable mode), is halved whenever the
    torque balance improved (the flow then turns into Newton's method near the minimum) and
    quadrupled whenever ``K + mu M`` is not positive definite (a step must descend). Returns
    ``(status, iterations, residual)``; ``Q`` holds the end state, whose stability the caller
    checks.
    """
    n = Q.shape[0]
    nb = push.shape[0]
    w = np.empty((n, 3))
    res = np.empty((nb, 3))
    step = np.empty((nb, 3))
    trial = np.empty_like(Q)
    rotate_elements(Q, push, trial)
    Q[:] = trial
    pivot_inverse = np.empty((nb, 3, 3))
    previous = np.inf
    norm = np.inf
    for iteration in range(20 * max_iterations):
        if not torque_residual(rod_data, load_data, Q, w, res):
            return STATUS_NO_STRETCH, iteration, np.inf
        norm = np.abs(res).max()
        if not np.isfinite(norm):
            return STATUS_NOT_FINITE, iteration, np.inf
        if norm <= tolerance:
            return STATUS_OK, iteration, norm
        if norm < previous:
            mu *= 0.5
        previous = norm
        if rod_data[6]:
            lower, diag, upper = jacobian_blocks(rod_data, load_data, Q, res)
        else:
            lower, diag, upper = jacobian_linear(rod_data, load_data, Q, w, nb)
        kd, ks = symmetric_tangent(lower, diag, upper)
        while factor(kd, ks, weights, -mu, pivot_inverse) != 0:
            mu = 4.0 * mu if mu > 0.0 else 1e-3 * weights.sum()
        solve_factored(ks, pivot_inverse, res, step)
        biggest = 0.0
        for r in range(nb):
            biggest = max(biggest, np.sqrt((step[r] ** 2).sum()))
        if biggest > max_step:
            step *= max_step / biggest
        rotate_elements(Q, step, trial)
        Q[:] = trial
    return STATUS_MAX_ITER, 20 * max_iterations, norm
